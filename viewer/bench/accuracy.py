"""Study "accuracy": what each cheaper way to shade costs in error, and what accuracy costs in time.

    python -m viewer bench [--quick] [--out DIR]      # DIR/results.csv, DIR/*.png, DIR/summary.md

One scene, a sphere lit by one point light, rendered by every variant on the same machine in
one run, each compared with the same ground truth: the analytic sphere (rays meet the true
sphere, exact normals), float64, k x k samples per pixel (16 x 16 in the full sweep), with
the variant's own exact lighting model (Blinn-Phong with shininess 4s is judged against Phong
with s, the look it imitates). Regions and metrics: :mod:`viewer.bench.metrics`; times:
:mod:`viewer.bench.gpu` and :class:`Timing`.
"""

from __future__ import annotations

import csv
import datetime
import io
import os
import platform
import statistics
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from .. import reference
from ..features import derive_features
from ..scene import scene_from_dict
from . import metrics
from .analytic import render_sphere
from .gpu import GpuBench, Unavailable
from .progress import Progress

# -- the scene -----------------------------------------------------------------------------

LIGHT_POSITION = [2.5, 2.0, 3.0]
EYE = [0.0, 0.0, 3.2]
MATERIAL = {"ka": 1.0, "kd": [0.5, 0.2, 0.1], "ks": 0.45}   # peak L_e ~0.95: nothing clips in 8 bits
AMBIENT = 0.05


def study_scene(subdivisions: int, shininess: float, size: int):
    """The unit sphere (builtin icosphere) with one white point light above right of the eye."""
    return scene_from_dict({
        "render": {"size": [size, size], "background": [0.0, 0.0, 0.0]},
        "camera": {"eye": EYE, "target": [0.0, 0.0, 0.0], "fov_y": 40.0},
        "ambient": {"color": AMBIENT},
        "lights": [{"type": "point", "position": LIGHT_POSITION, "color": 1.0}],
        "objects": [{"mesh": f"builtin:icosphere{subdivisions}",
                     "material": dict(MATERIAL, shininess=float(shininess))}],
    })


# -- sweeps ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Settings:
    size: int                      # frame width = height, pixels
    truth_samples: int             # ground truth: k x k rays per pixel
    meshes: tuple[int, ...]        # icosphere subdivisions swept
    shininess: tuple[float, ...]
    base_mesh: int                 # tessellation of every sweep but the tessellation one
    base_shininess: float
    msaa: tuple[int, ...]
    supersample: tuple[int, ...]
    mesh_truth: tuple[int, int]    # (subdivisions, supersampling) of the reference-based truth
    warmup: int                    # untimed frames before a variant's first image
    frames: int                    # timed frames per GPU variant and round, for each of the three times
    rounds: int                    # timing rounds over all variants (NumPy: one render a round)


FULL = Settings(size=256, truth_samples=16, meshes=(1, 2, 3, 4, 5, 6), shininess=(8.0, 64.0, 512.0),
                base_mesh=4, base_shininess=64.0, msaa=(2, 4, 8), supersample=(2, 3, 4), mesh_truth=(6, 4),
                warmup=3, frames=5, rounds=6)
QUICK = Settings(size=96, truth_samples=8, meshes=(1, 2, 3, 4), shininess=(8.0, 64.0, 512.0),
                 base_mesh=4, base_shininess=64.0, msaa=(2, 4, 8), supersample=(2, 4), mesh_truth=(5, 2),
                 warmup=2, frames=5, rounds=1)


@dataclass(frozen=True)
class Variant:
    name: str
    group: str                     # the question it answers
    renderer: str = "gpu"          # "gpu" | "reference" (NumPy rasteriser) | "analytic"
    mesh: int = 4                  # icosphere subdivisions
    shading: str = "fragment"
    specular: str = "blinn"
    shininess: float = 64.0
    renormalize: bool = True
    precision: str = "float32"
    specular_power: str = "pow"
    samples: int = 1               # MSAA
    supersample: int = 1           # k x k the size, box-filtered
    dtype: str = "float32"         # the arithmetic (reference: float32 or float64)
    truth_specular: str = ""       # the exact model judged against ("" = the variant's own)
    truth_shininess: float = 0.0   # 0 = the variant's own

    @property
    def truth(self) -> tuple[str, float]:
        return (self.truth_specular or self.specular, self.truth_shininess or self.shininess)

    @property
    def one_sample(self) -> bool:
        return self.samples == 1 and self.supersample == 1


def _s(x: float) -> str:
    return f"{x:g}"


def build_variants(settings: Settings) -> list[Variant]:
    base = Variant("", "", mesh=settings.base_mesh, shininess=settings.base_shininess)
    out: list[Variant] = []
    for s in settings.shininess:
        for k in settings.meshes:
            for shading in ("fragment", "vertex"):
                label = "per-fragment" if shading == "fragment" else "Gouraud"
                out.append(replace(base, name=f"{label} icosphere{k} s={_s(s)}", group="tessellation",
                                   mesh=k, shading=shading, shininess=s))
    for s in settings.shininess:
        for k in settings.meshes:
            out.append(replace(base, name=f"per-fragment, normal not renormalised, icosphere{k} s={_s(s)}",
                               group="normalisation", mesh=k, shininess=s, renormalize=False))
    for s in settings.shininess:
        out.append(replace(base, name=f"Phong s={_s(s)}", group="specular", specular="phong", shininess=s))
        out.append(replace(base, name=f"Blinn s={_s(s)} vs Phong s={_s(s)}", group="specular", shininess=s,
                           truth_specular="phong"))
        out.append(replace(base, name=f"Blinn s={_s(4 * s)} (4x) vs Phong s={_s(s)}", group="specular",
                           shininess=4 * s, truth_specular="phong", truth_shininess=s))
        out.append(replace(base, name=f"half precision s={_s(s)}", group="precision", shininess=s,
                           precision="half"))
        out.append(replace(base, name=f"Schlick power s={_s(s)}", group="power", shininess=s,
                           specular_power="schlick"))
    for s in sorted({settings.base_shininess, max(settings.shininess)}):
        for m in settings.msaa:
            out.append(replace(base, name=f"MSAA {m}x s={_s(s)}", group="sampling", shininess=s, samples=m))
        for k in settings.supersample:
            out.append(replace(base, name=f"supersampling {k}x{k} s={_s(s)}", group="sampling", shininess=s,
                               supersample=k))
    for dtype in ("float32", "float64"):
        out.append(replace(base, name=f"NumPy reference {dtype}", group="reference", renderer="reference",
                           dtype=dtype))
    k, ss = settings.mesh_truth
    out.append(replace(base, name=f"NumPy reference float64 icosphere{k} {ss}x{ss}", group="reference",
                       renderer="reference", dtype="float64", mesh=k, supersample=ss))
    out.append(replace(base, name="analytic sphere float64, 1 sample", group="reference", renderer="analytic",
                       dtype="float64", mesh=0))
    return out


# -- results ---------------------------------------------------------------------------------

# (name, type, meaning): results.csv's columns, in order. Empty cell = not applicable.
COLUMNS = [
    ("variant", str, "what was rendered"),
    ("group", str, "the question: tessellation, normalisation, specular, precision, power, sampling, reference"),
    ("renderer", str, "gpu (OpenGL), reference (NumPy rasteriser), analytic (exact sphere)"),
    ("mesh", str, "builtin mesh (icosphereK: 20 4^K faces); 'exact' for the analytic sphere"),
    ("faces", int, "triangles (0 for the analytic sphere)"),
    ("shading", str, "fragment | vertex (Gouraud)"),
    ("specular", str, "phong | blinn"),
    ("shininess", float, "the variant's exponent"),
    ("renormalize", int, "1: interpolated normal renormalised per fragment"),
    ("precision", str, "float32 | half (lighting inputs rounded to binary16)"),
    ("specular_power", str, "pow | schlick (c/(s - s c + c))"),
    ("samples", int, "MSAA samples per pixel"),
    ("supersample", int, "k: rendered k x k the size, box-filtered"),
    ("samples_effective", int, "samples per pixel as rendered, read off the edge pixels' coverage"),
    ("dtype", str, "arithmetic: float32 (GPU) or the reference's dtype"),
    ("truth_specular", str, "the exact model the variant is judged against"),
    ("truth_shininess", float, "and its shininess"),
    ("width", int, "frame width, pixels"),
    ("height", int, "frame height, pixels"),
    ("status", str, "ok, or why the variant could not run"),
    ("rms", float, "RMS error over the object pixels, linear L_e, per channel"),
    ("max_abs", float, "max abs error over the object pixels, linear"),
    ("psnr_srgb", float, "PSNR of the 8-bit sRGB encoding over the object pixels, dB"),
    ("share_off_srgb", float, "share of object pixels off by more than 1/255 in 8-bit sRGB"),
    ("interior_rms", float, "RMS error off the silhouette band, linear"),
    ("highlight_rms", float, "RMS error in the highlight (exact S >= 0.1, off the band), linear"),
    ("highlight_max", float, "max abs error in the highlight, linear"),
    ("edge_rms", float, "RMS error in the silhouette band, linear"),
    ("edge_max", float, "max abs error in the silhouette band, linear"),
    ("rms_vs_f64_same_mesh", float, "RMS vs the float64 reference of the same mesh with the exact model "
                                    "(interior, one sample): the shading/arithmetic error alone"),
    ("object_pixels", int, "pixels in the object region"),
    ("highlight_pixels", int, "pixels in the highlight region"),
    ("edge_pixels", int, "pixels in the silhouette band"),
    ("gpu_ms", float, "GPU time per frame, timer query, median"),
    ("frame_ms", float, "render time per frame, wall clock to glFinish (NumPy: its render time), median"),
    ("wall_ms", float, "whole frame with readback, median (NumPy: its render time)"),
    ("frames", int, "frames (or NumPy renders) timed for each median, all rounds together"),
    ("rounds", int, "interleaved timing rounds over all variants the frames came from"),
]
COLUMN_NAMES = [c[0] for c in COLUMNS]


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        if np.isnan(value):
            return ""
        return f"{value:.6g}"
    return str(value)


def write_csv(path: str, rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(COLUMN_NAMES)
    for row in rows:
        writer.writerow([_cell(row.get(name)) for name in COLUMN_NAMES])
    _atomic_text(path, buffer.getvalue())


def read_csv(path: str) -> list[dict]:
    """results.csv back as typed rows (empty cells: None)."""
    types = dict((name, kind) for name, kind, _ in COLUMNS)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [{k: (types[k](float(v)) if types[k] is int else types[k](v)) if v != "" else None
             for k, v in row.items()} for row in rows]


def _atomic_text(path: str, text: str) -> None:
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


# -- the run ---------------------------------------------------------------------------------

@dataclass
class Truth:
    frame: np.ndarray
    regions: metrics.Regions
    seconds: float


@dataclass
class Study:
    settings: Settings
    variants: list[Variant]
    truths: dict = field(default_factory=dict)       # (specular, shininess) -> Truth
    same_mesh: dict = field(default_factory=dict)    # (mesh, specular, shininess) -> (image, silhouette)

    def truth(self, key) -> Truth:
        hit = self.truths.get(key)
        if hit is None:
            specular, shininess = key
            scene = study_scene(self.settings.base_mesh, shininess, self.settings.size)
            start = time.perf_counter()
            sphere = render_sphere(scene, derive_features(scene, specular=specular, shading="fragment"),
                                   samples=self.settings.truth_samples)
            seconds = time.perf_counter() - start
            hit = self.truths[key] = Truth(sphere.image, metrics.Regions.from_truth(sphere.image[..., 3],
                                                                                    sphere.specular), seconds)
        return hit

    def same_mesh_reference(self, key):
        hit = self.same_mesh.get(key)
        if hit is None:
            mesh, specular, shininess = key
            scene = study_scene(mesh, shininess, self.settings.size)
            image, buffers = reference.render_buffers(scene, features=derive_features(scene, specular=specular,
                                                                                      shading="fragment"))
            hit = self.same_mesh[key] = (image, reference.silhouette_mask(buffers))
        return hit


def variant_features(scene, v: Variant):
    return derive_features(scene, specular=v.specular, shading=v.shading).with_(
        renormalize_normal=v.renormalize, precision=v.precision, specular_power=v.specular_power)


@dataclass
class Timing:
    """How to time one variant in a round, and its samples so far (seconds).

    The study times every variant in a few short interleaved rounds instead of all at once:
    on a shared machine the load from other processes changes over minutes, and interleaving
    spreads it evenly over the variants, so their ratios stay fair.
    """

    frame: object = None           # GpuFrame, for GPU variants
    render: object = None          # a callable, for NumPy renderers timed per round
    samples: dict = field(default_factory=lambda: {"gpu": [], "frame": [], "wall": []})
    rounds: int = 0

    def run_round(self, frames: int) -> None:
        if self.frame is not None:
            self.frame.warm_up(1)   # another variant ran in between: its program, its caches
            for key, values in self.frame.time_frames(frames).items():
                self.samples[key] += values
        else:
            start = time.perf_counter()
            self.render()
            self.samples["wall"].append(time.perf_counter() - start)
        self.rounds += 1

    def medians(self) -> dict:
        def ms(key):
            values = self.samples[key]
            return statistics.median(values) * 1e3 if values else float("nan")

        wall = ms("wall")
        return {"gpu_ms": ms("gpu"), "frame_ms": ms("frame") if self.frame is not None else wall,
                "wall_ms": wall, "frames": len(self.samples["wall"]), "rounds": max(1, self.rounds)}


def render_variant(study: Study, gpu: GpuBench, v: Variant) -> tuple[np.ndarray, Timing]:
    """The variant's image, and how to time it; raises Unavailable."""
    settings = study.settings
    size = (settings.size, settings.size)
    scene = study_scene(max(v.mesh, 0), v.shininess, settings.size)
    features = variant_features(scene, v)
    if v.renderer == "gpu":
        frame = gpu.frame(scene, size, features, samples=v.samples, supersample=v.supersample)
        frame.warm_up(settings.warmup)
        return frame.whole_frame(), Timing(frame=frame)
    if v.renderer == "reference":
        def render():
            return reference.render(scene, features=features, supersample=v.supersample,
                                    dtype=np.dtype(v.dtype).type)
    else:
        def render():
            return render_sphere(scene, features, samples=1).image
    start = time.perf_counter()
    image = render()
    seconds = time.perf_counter() - start
    if v.supersample > 1:   # seconds a frame: timed once, not again in the rounds
        timing = Timing()
        timing.samples["wall"].append(seconds)
        return image, timing
    return image, Timing(render=render)


def run_variant(study: Study, gpu: GpuBench, v: Variant) -> tuple[dict, Timing | None]:
    """The variant's CSV row (parameters, errors against the truth; times come later)."""
    settings = study.settings
    scene = study_scene(max(v.mesh, 0), v.shininess, settings.size)
    truth_specular, truth_shininess = v.truth
    row = {name: value for name, value in asdict(v).items() if name in COLUMN_NAMES}
    row.update(variant=v.name, mesh=f"icosphere{v.mesh}" if v.renderer != "analytic" else "exact",
               faces=scene.objects[0].geometry.face_count if v.renderer != "analytic" else 0,
               truth_specular=truth_specular, truth_shininess=truth_shininess, width=settings.size,
               height=settings.size, status="ok")
    try:
        image, timing = render_variant(study, gpu, v)
    except Unavailable as exc:
        row["status"] = f"unavailable: {exc}"
        return row, None
    truth = study.truth(v.truth)
    row["samples_effective"] = metrics.effective_samples(image[..., 3])
    row.update(metrics.frame_errors(image, truth.frame, truth.regions))
    if v.one_sample and v.renderer != "analytic":
        same, silhouette = study.same_mesh_reference((v.mesh, truth_specular, truth_shininess))
        row["rms_vs_f64_same_mesh"] = metrics.interior_rms(image, same, silhouette)
    return row, timing


def _load_average() -> str:
    try:
        return ", ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "?"


def machine_description(gpu: GpuBench) -> dict[str, str]:
    return {"machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.system()} {platform.release()}",
            "renderer": gpu.renderer_name(),
            "date": datetime.date.today().isoformat(),
            "load": _load_average()}


def run(quick: bool, out_dir: str) -> int:
    settings = QUICK if quick else FULL
    variants = build_variants(settings)
    study = Study(settings, variants)
    truth_keys = sorted({v.truth for v in variants})
    same_mesh_keys = sorted({(v.mesh, *v.truth) for v in variants if v.one_sample and v.renderer != "analytic"})
    steps = len(truth_keys) + len(same_mesh_keys) + len(variants) * (1 + settings.rounds)
    rows, timings = [], []
    started = time.perf_counter()
    with GpuBench() as gpu, Progress(steps, "accuracy") as bar:
        machine = machine_description(gpu)
        for key in truth_keys:
            study.truth(key)
            bar.step(f"ground truth {key[0]} s={_s(key[1])}")
        for key in same_mesh_keys:
            study.same_mesh_reference(key)
            bar.step(f"float64 reference icosphere{key[0]} {key[1]} s={_s(key[2])}")
        for v in variants:
            row, timing = run_variant(study, gpu, v)
            rows.append(row)
            timings.append(timing)
            bar.step(v.name)
        for timing_round in range(1, settings.rounds + 1):
            for v, timing in zip(variants, timings):
                if timing is not None and (timing.frame is not None or timing.render is not None):
                    timing.run_round(settings.frames)
                bar.step(f"timing round {timing_round}/{settings.rounds}: {v.name}")
        for row, timing in zip(rows, timings):
            if timing is not None:
                row.update(timing.medians())
        machine["load"] += f" at the start, {_load_average()} at the end"
    elapsed = time.perf_counter() - started

    os.makedirs(out_dir, exist_ok=True)
    write_csv(os.path.join(out_dir, "results.csv"), rows)
    from .plots import write_plots

    plots = write_plots(rows, out_dir, base_mesh=settings.base_mesh)
    summary = summarize(rows, settings, machine, elapsed, quick, study)
    _atomic_text(os.path.join(out_dir, "summary.md"), summary)
    print(summary)
    print(f"wrote {os.path.join(out_dir, 'results.csv')}, {', '.join(plots)} and summary.md in {out_dir}")
    return 0


# -- the summary -----------------------------------------------------------------------------

def ok_rows(rows):
    return [r for r in rows if r["status"] == "ok"]


STUDY_MODEL = "blinn"   # every sweep but the Phong/Blinn one renders the default Blinn-Phong


def in_front(row: dict, shininess: float) -> bool:
    """Whether a row competes in the Pareto front of Blinn-Phong at this shininess: GPU variants
    (the viewer's choices) that render that picture. Left out: the NumPy renderers, the rows
    judged against Phong (another picture), and emulated half precision (its time is float32's
    plus the rounding, not what real mediump hardware would take)."""
    return (row["status"] == "ok" and row["renderer"] == "gpu" and row["truth_shininess"] == shininess
            and row["truth_specular"] == STUDY_MODEL and row["group"] != "precision")


def pareto_rows(rows, error: str, shininess: float, cost: str = "wall_ms") -> list[dict]:
    """The Pareto-optimal rows (see :func:`in_front`) for ``error`` against ``cost``."""
    rows = [r for r in rows if in_front(r, shininess)]
    front = metrics.pareto_front([r[cost] for r in rows], [r.get(error, float("nan")) for r in rows])
    return [rows[i] for i in front]


def _fmt(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return "-"
    return f"{x:.{digits}g}"


def combined_front(rows, shininess: float) -> list[str]:
    """The short table: every variant on the object-RMS or the highlight-RMS front, by time."""
    fronts = {"object": pareto_rows(rows, "rms", shininess), "highlight": pareto_rows(rows, "highlight_rms", shininess)}
    names = {r["variant"]: r for front in fronts.values() for r in front}
    lines = [f"Pareto-optimal choices, Blinn-Phong with shininess {_s(shininess)} (on the front of object RMS "
             "error, of highlight RMS error, or both, against whole-frame time):", "",
             "| choice | ms / frame | RMS | highlight RMS | edge RMS | PSNR dB | off >1/255 | front |",
             "|---|---|---|---|---|---|---|---|"]
    for r in sorted(names.values(), key=lambda r: r["wall_ms"]):
        on = [k for k, front in fronts.items() if any(x["variant"] == r["variant"] for x in front)]
        name = r["variant"].replace(f" s={_s(shininess)}", "")
        if r["samples"] > 1 and r["samples_effective"] != r["samples"]:
            name += f" ({r['samples_effective']} samples as rendered)"
        lines.append(f"| {name} | {_fmt(r['wall_ms'])} | {_fmt(r['rms'])} | {_fmt(r['highlight_rms'])} | "
                     f"{_fmt(r['edge_rms'])} | {_fmt(r['psnr_srgb'])} | {r['share_off_srgb']:.1%} | "
                     f"{' + '.join(on)} |")
    return lines + [""]


def summarize(rows, settings: Settings, machine: dict, elapsed: float, quick: bool, study: Study) -> str:
    command = "python -m viewer bench" + (" --quick" if quick else "")
    truth_s = statistics.median(t.seconds for t in study.truths.values())
    lines = [f"# What accuracy costs ({'quick' if quick else 'full'} sweep)", "",
             f"`{command}`, {machine['date']}; {machine['machine']}; GL: {machine['renderer']}.",
             f"{settings.size}x{settings.size} frames; ground truth: analytic sphere, float64, "
             f"{settings.truth_samples}x{settings.truth_samples} samples per pixel ({truth_s:.1f} s a frame); "
             f"{len(rows)} variants, {elapsed:.0f} s in all.",
             f"Times: medians over {settings.frames * settings.rounds} frames a variant (NumPy: "
             f"{settings.rounds} renders), taken in {settings.rounds} interleaved rounds over all variants; "
             f"load average (1, 5, 15 min) {machine['load']}.", ""]
    lines += combined_front(rows, settings.base_shininess)
    for shininess in settings.shininess:
        for title, error in (("object RMS error", "rms"), ("highlight RMS error", "highlight_rms")):
            lines += [f"Blinn-Phong, shininess {_s(shininess)}: Pareto-optimal GPU variants for {title} "
                      "vs whole-frame time:", "",
                      "| variant | wall ms | frame ms | RMS | highlight RMS | edge RMS | PSNR dB | off >1/255 |",
                      "|---|---|---|---|---|---|---|---|"]
            for r in pareto_rows(rows, error, shininess):
                lines.append(f"| {r['variant']} | {_fmt(r['wall_ms'])} | {_fmt(r['frame_ms'])} | {_fmt(r['rms'])} | "
                             f"{_fmt(r['highlight_rms'])} | {_fmt(r['edge_rms'])} | {_fmt(r['psnr_srgb'])} | "
                             f"{r['share_off_srgb']:.1%} |")
            lines.append("")
    lines += ["The NumPy renderers (not choices for the viewer; their time per frame):", "",
              "| variant | time ms | RMS | highlight RMS | RMS vs float64, same mesh |", "|---|---|---|---|---|"]
    for r in ok_rows(rows):
        if r["renderer"] != "gpu":
            lines.append(f"| {r['variant']} | {_fmt(r['wall_ms'])} | {_fmt(r['rms'])} | {_fmt(r['highlight_rms'])} | "
                         f"{_fmt(r.get('rms_vs_f64_same_mesh'))} |")
    lines.append("")
    skipped = [r for r in rows if r["status"] != "ok"]
    for r in skipped:
        lines.append(f"- {r['variant']}: {r['status']}")
    return "\n".join(lines) + "\n"
