"""Command line: ``python -m viewer [view|render|shaders|sweep|export|bench] ...`` (docs/commands.md).

Exit status 0 on success; 2 on bad input, with one line on stderr that names
the file and the field, no traceback, and no output file written.
"""

from __future__ import annotations

import argparse
import os
import sys

from .context import DRIVER_ENV, DRIVERS
from .errors import ViewerError
from .features import DEFAULT_SPECIALISE, SPECIALISE_MODES
from .scene import MAX_IMAGE_SIZE, SHADING_MODES, SPECULAR_MODELS
from .tonemap import TONEMAP_CODES


class _Parser(argparse.ArgumentParser):
    # A function adding this parser's arguments when it first parses, so that a command's module
    # loads only when that command runs.
    add_later = None

    def error(self, message):  # one line, exit 2 (argparse prints usage + message by default)
        raise ViewerError(f"{self.prog}: {message}")

    def parse_known_args(self, args=None, namespace=None):
        if self.add_later is not None:
            add, self.add_later = self.add_later, None
            add(self)
        return super().parse_known_args(args, namespace)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size must be WIDTHxHEIGHT, e.g. 640x480, got {text!r}") from None
    if not (1 <= w <= MAX_IMAGE_SIZE and 1 <= h <= MAX_IMAGE_SIZE):
        raise argparse.ArgumentTypeError(f"--size sides must be between 1 and {MAX_IMAGE_SIZE}, got {text!r}")
    return w, h


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m viewer", description="Phong / Blinn-Phong shading viewer.")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    view = sub.add_parser("view", help="open the interactive viewer (the default command)")
    view.add_argument("scene", nargs="?", help="scene file (default: the shipped default scene)")
    view.add_argument(
        "--shader-dir", help="load and hot-reload shaders from this folder (the files it lacks: the shipped ones)"
    )
    view.add_argument("--size", type=_size, help="window size WxH")

    render = sub.add_parser(
        "render", help="render a scene or mesh headless (EGL): PNG, EXR, or an animation with --turntable"
    )
    render.add_argument("scene")
    render.add_argument(
        "-o",
        "--output",
        required=True,
        help="output .png (sRGB of the tone-mapped L_e) or .exr (linear float, alpha = coverage)",
    )
    render.add_argument("--npy", help="also write the float32 (H, W, 4) linear image")
    render.add_argument("--size", type=_size, help="image size WxH (default: the scene's)")
    render.add_argument("--specular", choices=SPECULAR_MODELS)
    render.add_argument("--shading", choices=SHADING_MODES)
    _renderer_arguments(render)
    render.add_argument("--uber", action="store_true", help="use the all-features uber shader")
    render.add_argument(
        "--specialise",
        choices=SPECIALISE_MODES,
        default=DEFAULT_SPECIALISE,
        help=f"compile each object's own effects (object) or the scene's union for all (scene); default {DEFAULT_SPECIALISE}",
    )
    render.add_argument(
        "--uniform",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a user uniform of the shader (a number, a comma list for a vector, true/false); repeatable",
    )
    render.add_argument(
        "--turntable",
        type=int,
        metavar="N",
        help="N frames orbiting once about the camera's up axis (-o .gif, .webp, .png, .mp4)",
    )
    render.add_argument("--term", help="draw one term of L_o: ambient|diffuse|specular|light:N (1-based)")
    render.add_argument("--exposure", type=float, default=0.0, help="PNG exposure in stops (the .npy/.exr stay linear)")
    render.add_argument(
        "--tonemap", choices=tuple(TONEMAP_CODES), default="clamp", help="PNG tone mapping (default clamp)"
    )
    render.add_argument("--driver", choices=DRIVERS, help=f"OpenGL driver (default: ${DRIVER_ENV}, else auto)")
    render.add_argument(
        "--info",
        action="store_true",
        help="print the OpenGL renderer, the context backend and the render policy in use (one line)",
    )

    shaders = sub.add_parser("shaders", help="print the fragment shader exactly as compiled for a scene")
    shaders.add_argument("scene", nargs="?")
    shaders.add_argument("--eject", metavar="DIR", help="copy the shipped shaders into DIR to start from")
    shaders.add_argument("--features", action="store_true", help="print the derived feature set instead")
    shaders.add_argument(
        "--object",
        type=int,
        metavar="N",
        help="the program object N (1-based, in the file's order) is drawn with (default: the scene's union)",
    )
    shaders.add_argument("--stage", choices=("frag", "vert"), default="frag")
    shaders.add_argument("--specular", choices=SPECULAR_MODELS)
    shaders.add_argument("--shading", choices=SHADING_MODES)
    shaders.add_argument("--uber", action="store_true")
    shaders.add_argument("--term", help="the shader of a term view: ambient|diffuse|specular|light:N")
    shaders.add_argument(
        "--program",
        choices=("mesh", "flat", "gbuffer", "deferred"),
        default="mesh",
        help="which of the renderer's programs (default: the lighting, mesh)",
    )
    shaders.add_argument("--shader-dir")

    export = sub.add_parser("export", help="write an interactive figure: one self-contained HTML file (WebGL2)")
    export.add_argument("scene")
    export.add_argument("-o", "--output", required=True, help="output .html")
    export.add_argument("--size", type=_size, help="canvas size WxH (default: the scene's)")

    sweep = sub.add_parser("sweep", help="render a labelled grid of a scene with fields varied")
    sweep.add_later = _sweep_arguments

    bench = sub.add_parser("bench", help="measure what accuracy costs in time, and speed")
    bench.add_later = _bench_arguments
    return parser


def _renderer_arguments(parser) -> None:
    """The options render and sweep share: which renderer draws, from which shaders."""
    parser.add_argument("--reference", action="store_true", help="use the NumPy float64 reference renderer")
    parser.add_argument("--shader-dir", help="load shaders from this folder (the files it lacks: the shipped ones)")


def _sweep_arguments(parser) -> None:
    from .figures.sweep import add_arguments

    add_arguments(parser)
    _renderer_arguments(parser)
    parser.add_argument("--size", type=_size, help="cell size WxH (default: the scene's)")


def _bench_arguments(parser) -> None:
    from .bench import STUDIES

    parser.add_argument("--quick", action="store_true", help="a reduced run (under two minutes)")
    parser.add_argument("--out", default="bench-results", help="folder for the study's results")
    parser.add_argument("--study", default="accuracy", help=f"which study to run ({', '.join(STUDIES)})")


def _check_shader_dir(path: str | None) -> str | None:
    if path is None:
        return None
    if not os.path.isdir(path):
        raise ViewerError(f"--shader-dir {path}: not a directory")
    return path  # it may hold only the files it changes (renderer/programs.py: program_sources)


def _small_pages_for_new_arrays() -> None:
    """NumPy asks the kernel for transparent huge pages for big arrays (madvise); a one-shot
    render faults each of its big arrays in once, and on a VM those faults cost a big mesh's
    render about a quarter of its time (docs/speed.md, "Big meshes"). NumPy's own switch
    (NUMPY_MADVISE_HUGEPAGE) is read at its import, before the command is known."""
    import numpy as np

    multiarray = getattr(getattr(np, "_core", None), "multiarray", None)
    setter = getattr(multiarray, "_set_madvise_hugepage", None)
    if setter is not None and "NUMPY_MADVISE_HUGEPAGE" not in os.environ:  # the user's setting wins
        setter(False)


def cmd_render(args) -> int:
    _small_pages_for_new_arrays()
    from .features import derive_features
    from .inputs import as_scene
    from .io.images import image_writer, write_npy
    from .renderer.user_uniforms import apply_overrides
    from .tonemap import check_exposure

    scene = as_scene(args.scene, args.size)  # a scene file, or a mesh file with its own materials
    shader_dir = _check_shader_dir(args.shader_dir)
    given = apply_overrides(scene, args.uniform)
    args.exposure = check_exposure(args.exposure)
    if args.driver:
        os.environ[DRIVER_ENV] = args.driver  # every context this command makes
    from .renderer.policy import requested_policy

    requested_policy()  # a bad VIEWER_POLICY: one line, before any work
    for path in (args.output, args.npy):
        if path and os.path.isdir(path):
            raise ViewerError(f"{path}: is a directory, cannot write an image there")
    features = derive_features(scene, specular=args.specular, shading=args.shading, uber=args.uber, term=args.term)
    if args.reference:
        features = features.with_(uber=False)
    if args.turntable is not None:
        from .figures.turntable import run

        return run(args, scene, features, shader_dir)
    write = image_writer(args.output, args.exposure, args.tonemap)
    if args.reference:
        from . import reference

        image = reference.render(scene, size=args.size, features=features, specialise=args.specialise)
        if args.info:
            print("renderer: the NumPy float64 reference (no OpenGL)")
    else:
        from .context import info_line
        from .renderer import HeadlessRenderer

        with HeadlessRenderer(shader_dir=shader_dir, expected_frames=1, specialise=args.specialise) as renderer:
            renderer.renderer.uniform_values.option_names = set(given)  # their errors name --uniform
            if args.info:
                print(info_line(renderer.ctx, renderer.renderer.policy))
            image = renderer.render(scene, size=args.size, features=features)
    write(image)
    if args.npy:
        write_npy(args.npy, image)
    return 0


def cmd_shaders(args) -> int:
    from . import resources
    from .features import derive_features, object_features
    from .io.scene_load import load_scene
    from .renderer.programs import program_sources

    if args.eject:
        from .resources import eject_shaders

        for name in eject_shaders(args.eject):
            print(os.path.join(args.eject, name))
        return 0
    if args.scene is None:
        raise ViewerError("shaders: give a SCENE (prints its fragment shader) or --eject DIR")
    scene = load_scene(args.scene)
    features = derive_features(scene, specular=args.specular, shading=args.shading, uber=args.uber, term=args.term)
    if args.object is not None:  # 1-based, as [[objects]] are counted in the file (and light:N)
        count = len(scene.objects)
        if not 1 <= args.object <= count:
            raise ViewerError(
                f"{args.scene}: shaders --object {args.object}: the scene has {count} objects (1 to {count})"
            )
        if args.program == "deferred":  # docs/specialisation.md: its one full-screen pass lights every object
            raise ViewerError(
                f"{args.scene}: shaders --object {args.object} --program deferred: the deferred pass lights"
                " every object with the scene's union; leave out --object to print it"
            )
        features = object_features(scene, args.object - 1, features)
    if args.features:
        print(features.describe())
        return 0
    shader_dir = _check_shader_dir(args.shader_dir) or resources.shader_dir()
    vert, frag = program_sources(features, args.program, shader_dir)  # a one-file folder over the shipped
    sys.stdout.write((frag if args.stage == "frag" else vert).text)
    return 0


def cmd_view(args) -> int:
    from .app import run_viewer

    return run_viewer(args.scene, shader_dir=_check_shader_dir(args.shader_dir), size=args.size)


def cmd_sweep(args) -> int:
    from .figures.sweep import run

    return run(args, args.size)


def cmd_export(args) -> int:
    from .figures.webfig import run

    return run(args)


def cmd_bench(args) -> int:
    from .bench import run_bench

    return run_bench(study=args.study, quick=args.quick, out_dir=args.out)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
        command = args.command or "view"
        if args.command is None:
            args = build_parser().parse_args(["view"] + argv)
        return {
            "view": cmd_view,
            "render": cmd_render,
            "shaders": cmd_shaders,
            "sweep": cmd_sweep,
            "export": cmd_export,
            "bench": cmd_bench,
        }[command](args)
    except ViewerError as exc:
        message = " ".join(str(exc).split()) if not isinstance(exc, _multiline_errors()) else str(exc)
        print(f"error: {message}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        return 130


def exit_process(argv, status: int):
    """End ``python -m viewer ARGV`` with ``status``. After ``render`` (its files written and
    closed) the process ends at once, stdout and stderr flushed (os._exit): tearing down the
    interpreter, NumPy and Mesa takes tens of ms (docs/speed.md) and does nothing a finished
    render needs. Other commands, and main() called in-process, exit as usual."""
    if argv[:1] == ["render"]:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except OSError:  # a closed pipe: nothing more can be written anyway
            pass
        os._exit(status)
    sys.exit(status)


def _multiline_errors():
    from .errors import ShaderError

    return (ShaderError,)
