#!/bin/sh
# Set up a fresh Debian machine (as root, or with sudo) for the viewer and its tests:
# system packages only when missing, then a virtual environment in .venv with the project.
#   sh scripts/setup.sh          the viewer (window + control panel)
#   sh scripts/setup.sh --test   also the test tools (pytest, hypothesis, glslang, Xvfb, xdotool, Chromium)
set -eu
cd "$(dirname "$0")/.."
extras="ui"
[ "${1:-}" = "--test" ] && extras="test"

need=""
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
have_lib libEGL.so.1 || need="$need libegl1"
have_lib libGL.so.1 || need="$need libgl1"
# Mesa's drivers (llvmpipe) for EGL and GLX
[ -e /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so ] || [ -e /usr/lib/aarch64-linux-gnu/dri/swrast_dri.so ] \
    || ls /usr/lib/*/dri/swrast_dri.so >/dev/null 2>&1 || need="$need libgl1-mesa-dri libegl-mesa0"
command -v python3 >/dev/null 2>&1 || need="$need python3"
python3 -c "import venv, ensurepip" >/dev/null 2>&1 || need="$need python3-venv"
# A C compiler and Python's headers build viewer/mesh/_mesh_kernels/ (the big-mesh passes).
command -v cc >/dev/null 2>&1 || need="$need gcc libc6-dev"
python3 -c "import os, sysconfig; raise SystemExit(not os.path.exists(os.path.join(sysconfig.get_paths()['include'], 'Python.h')))" \
    >/dev/null 2>&1 || need="$need python3-dev"
if [ "$extras" = "test" ]; then
    command -v Xvfb >/dev/null 2>&1 || need="$need xvfb"
    command -v xdotool >/dev/null 2>&1 || need="$need xdotool"
    command -v glslangValidator >/dev/null 2>&1 || need="$need glslang-tools"
    # the web figure's browser test (tests/test_webfig_browser.py): Debian's Chromium, driven by
    # Playwright's Python package; Playwright never downloads a browser of its own.
    [ -x /usr/bin/chromium ] || need="$need chromium"
fi
if [ -n "$need" ]; then
    echo "setup: installing system packages:$need"
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $need >/dev/null
fi

[ -x .venv/bin/python ] || python3 -m venv .venv
log=.venv/setup.log
export PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1   # the browser test uses /usr/bin/chromium
if ! { .venv/bin/python -m pip install -q --upgrade pip && .venv/bin/python -m pip install -q -e ".[$extras]"; } >"$log" 2>&1; then
    tail -n 30 "$log" >&2
    echo "setup: pip install failed (full log: $log)" >&2
    exit 1
fi
# An editable install compiles no bytecode (a plain one does): without it every run recompiles
# the viewer's modules (~30-40 ms of each `render`). Stale files are recompiled as Python finds them.
.venv/bin/python -m compileall -q viewer >/dev/null
