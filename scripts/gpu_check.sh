#!/bin/sh
# The checks to run the day a machine with a real GPU (an EGL device, e.g. NVIDIA) is at hand:
# the GL-vs-reference frame suites, the stability suite and the GLSL twin on its driver (and on
# llvmpipe beside it), the speed study and the hot-reload latency, summed up in one short report
# (GL renderer, worst errors per suite and driver, frame times), and the render policy's decisions
# measured on this GL (scripts/measure_policy.py: big meshes with the covering pass on and off,
# stand-ins on and off, upload steps, first exact draws by timer queries), whose figures go to
# policy.json beside the report. Full run: a few minutes (more with 16M faces on a CPU).
#   sh scripts/gpu_check.sh [--quick] [--out REPORT.md] [--drivers auto,llvmpipe] [--policy-faces 1M,4M,16M]
# --quick: a few tests per suite, small frames, 4 saves, 64k/256k-face meshes (what CI runs, on llvmpipe).
# Exit status: 0 when every step passed; 1 otherwise (the report says which step failed).
set -u
cd "$(dirname "$0")/.."
quick=0; out="gpu-check/report.md"; drivers="auto,llvmpipe"; policy_faces=""
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1; drivers="auto" ;;
        --out) out="$2"; shift ;;
        --drivers) drivers="$2"; shift ;;
        --policy-faces) policy_faces="$2"; shift ;;
        *) echo "gpu_check: unknown option $1 (use --quick, --out FILE, --drivers LIST, --policy-faces LIST)" >&2
           exit 2 ;;
    esac
    shift
done
[ -x .venv/bin/python ] || sh scripts/setup.sh --test || exit 1
PY=.venv/bin/python
work=$(mktemp -d "${TMPDIR:-/tmp}/gpu-check.XXXXXX")
trap 'rm -rf "$work"' EXIT INT TERM
mkdir -p "$(dirname "$out")"
# Each step: its output in $work/NAME.txt, its exit status in $work/NAME.rc, its seconds in $work/NAME.s.
step() {
    name=$1; shift
    echo "gpu_check: $name ..." >&2
    start=$(date +%s)
    "$@" >"$work/$name.txt" 2>&1
    echo $? >"$work/$name.rc"
    echo $(( $(date +%s) - start )) >"$work/$name.s"
}

SUITES="tests/test_frames.py tests/test_features.py tests/test_render_paths.py tests/test_lighting.py
        tests/test_stability_frames.py tests/test_stability_lighting.py"
if [ $quick = 1 ]; then
    select="default or shininess_1e6 or grazing or twin"; speed="--quick"; saves=4; window=320x240
    policy_args="--faces ${policy_faces:-64k,256k} --size 256x192 --frames 3 --no-stand-ins"
else
    select=""; speed=""; saves=20; window=1280x800
    policy_args="--faces ${policy_faces:-1M,4M,16M} --size 1280x800 --frames 5"
fi
policy_json="$(dirname "$out")/policy.json"
step renderer $PY -m viewer render assets/scenes/default.toml -o "$work/default.png" --info
suites() {  # SUITES is a list of paths: split on purpose
    # shellcheck disable=SC2086
    $PY -m pytest -q -p no:cacheprovider --gl-drivers "$drivers" --worst-errors-json "$work/worst.json" "$@" $SUITES
}
if [ -n "$select" ]; then step suites suites -k "$select"; else step suites suites; fi
step speed $PY -m viewer bench --study specialise $speed --out "$work/speed"
# The window goes through GLX (a private Xvfb where DISPLAY is unset: Mesa, not the GPU).
step reload $PY -m viewer.bench.reload --saves $saves --size $window
# shellcheck disable=SC2086
step policy $PY scripts/measure_policy.py $policy_args --out "$policy_json"

$PY - "$work" "$out" "$quick" "$drivers" "$policy_json" <<'EOF'
"""Sum the steps up in a short Markdown report."""
import json, os, platform, sys, time

work, out, quick, drivers, policy_json = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4], sys.argv[5]


def text(name):
    with open(os.path.join(work, name + ".txt")) as fh:
        return fh.read()


def status(name):
    rc = int(open(os.path.join(work, name + ".rc")).read())
    seconds = open(os.path.join(work, name + ".s")).read().strip()
    return ("passed" if rc == 0 else f"FAILED (exit {rc})") + f", {seconds} s"


renderer = [l for l in text("renderer").splitlines() if l.startswith("renderer: ")]
lines = [f"# GPU check{' (quick)' if quick else ''}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}", "",
         f"- GL renderer (auto): {renderer[0][len('renderer: '):] if renderer else 'none: ' + text('renderer').strip()}",
         f"- drivers compared: {drivers} (auto = the first EGL device)",
         f"- machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}, Python {platform.python_version()}",
         "", "## Steps", ""]
for name, what in (("renderer", "render --info"), ("suites", "frame, stability and GLSL-twin suites"),
                   ("speed", "speed study (specialised vs uber shader, per object vs per scene)"), ("reload", "hot-reload latency"),
                   ("policy", "render policy measurements")):
    lines.append(f"- {what}: {status(name)}")
summary = [l for l in text("suites").splitlines() if " passed" in l or " failed" in l or " error" in l]
lines += ["", f"pytest: {summary[-1].strip('= ') if summary else 'no summary (see the failure above)'}"]
failed = [l for l in text("suites").splitlines() if l.startswith(("FAILED", "ERROR"))]
lines += [f"    {l}" for l in failed[:20]]

lines += ["", "## Worst errors per suite and driver", ""]
try:
    rows = json.load(open(os.path.join(work, "worst.json")))
except (OSError, ValueError):
    rows = []
names = sorted({r["driver"] for r in rows})
lines += ["| suite | quantity | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]
table = {}


def cell(value):  # a Markdown table cell: | would end it
    return str(value).replace("|", "\\|")


for r in rows:
    table.setdefault((r["suite"], r["quantity"]), {})[r["driver"]] = r
for (suite, quantity), cells in sorted(table.items()):
    lines.append(f"| {suite} | {cell(quantity)} | " + " | ".join(
        f"{cells[d]['error']:.3g} ({cell(cells[d]['where'])})" if d in cells else "-" for d in names) + " |")

lines += ["", "## Frame times (speed study)", ""]
try:
    lines += open(os.path.join(work, "speed", "specialise.md")).read().strip().splitlines()
except OSError:
    lines += ["(no results)"] + text("speed").strip().splitlines()[-5:]
lines += ["", "## Per-object variants vs the scene's union (speed study)", ""]
try:
    lines += open(os.path.join(work, "speed", "specialise_objects.md")).read().strip().splitlines()
except OSError:
    lines += ["(no results)"]
lines += ["", "## Hot-reload latency (viewer window)", "", "```"]
lines += [l for l in text("reload").splitlines() if l.strip()][-30:] + ["```", ""]
lines += ["## Render policy: the decisions measured on this GL (scripts/measure_policy.py)", "",
          f"Every figure: {policy_json}. Decisions: the covering pass pays (wall clock, still / moving camera), a "
          "stand-in is needed (an exact frame over the frame budget), frames for the coherent order to repay, the "
          "largest upload step within half a frame budget (docs/drivers.md, \"Render policies\").", ""]
policy_lines = [l for l in text("policy").splitlines() if l.startswith(("|", "renderer: "))]
lines += policy_lines or ["(no results)"] + text("policy").strip().splitlines()[-5:]
lines.append("")

tmp = out + ".tmp"
with open(tmp, "w") as fh:
    fh.write("\n".join(lines))
os.replace(tmp, out)
print(f"gpu_check: report written to {out}", file=sys.stderr)
EOF
for name in renderer suites speed reload policy; do
    [ "$(cat "$work/$name.rc")" = 0 ] || exit 1
done
exit 0
