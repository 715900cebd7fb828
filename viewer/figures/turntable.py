"""Turntables: ``python -m viewer render SCENE --turntable N -o spin.gif|.webp|.png|.mp4``.

The camera orbits once about its up axis through the target in N frames, frame k at the angle
2 pi k / N (frame 0 is the scene's own view); target, up and the lens stay as they are.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ViewerError
from ..features import DEFAULT_SPECIALISE
from ..scene import Camera
from ..transforms import orbit_camera

MAX_FRAMES = 3600
FRAMES_PER_SECOND = 25  # 40 ms a frame: GIF delays are whole centiseconds


def check_frame_count(count: int) -> int:
    if not 1 <= count <= MAX_FRAMES:
        raise ViewerError(f"--turntable {count}: the number of frames must be between 1 and {MAX_FRAMES}")
    return count


def turntable_cameras(camera: Camera, count: int) -> list[Camera]:
    """The N cameras of one orbit; the first is ``camera`` itself."""
    return [camera] + [orbit_camera(camera, 2.0 * math.pi * k / count) for k in range(1, count)]


def render_turntable(
    scene,
    count: int,
    size=None,
    features=None,
    reference: bool = False,
    shader_dir: str | None = None,
    on_frame=None,
    renderer=None,
    uniform_options=(),
    specialise: str = DEFAULT_SPECIALISE,
) -> None:
    """Render the N frames; ``on_frame(k, image)`` receives each (H, W, 4) float32 frame as
    ``render`` gives it (the image may be reused for the next frame). ``renderer``: a
    HeadlessRenderer to draw with (default: one made for the turntable); ``uniform_options``: the
    user uniforms given as --uniform (their errors name the option); ``specialise``: object | scene."""
    size = tuple(size or scene.render.size)
    cameras = turntable_cameras(scene.camera, count)
    if reference:
        from .. import reference as ref

        for k, camera in enumerate(cameras):
            on_frame(k, ref.render(scene, size=size, features=features, camera=camera, specialise=specialise))
        return
    from ..renderer import HeadlessRenderer

    frame = np.empty((size[1], size[0], 4), dtype=np.float32)
    if renderer is not None:
        for k, camera in enumerate(cameras):
            on_frame(k, renderer.render(scene, size=size, features=features, camera=camera, out=frame))
        return
    with HeadlessRenderer(shader_dir=shader_dir, specialise=specialise) as own:
        own.renderer.uniform_values.option_names = set(uniform_options)
        render_turntable(scene, count, size, features, on_frame=on_frame, renderer=own)


def run(args, scene, features, shader_dir) -> int:
    """``render --turntable N``: validate the outputs, render with a progress bar, then write."""
    from ..bench.progress import Progress
    from ..io.images import animation_writer, write_npy
    from ..tonemap import display_pixels

    count = check_frame_count(args.turntable)
    write = animation_writer(args.output, FRAMES_PER_SECOND)
    size = tuple(args.size or scene.render.size)
    pixels = np.empty((count, size[1], size[0], 3), dtype=np.uint8)
    floats = np.empty((count, size[1], size[0], 4), dtype=np.float32) if args.npy else None

    with Progress(count, "turntable", summary=True) as bar:

        def keep(k, image):
            pixels[k] = display_pixels(image[..., :3], args.exposure, args.tonemap)
            if floats is not None:
                floats[k] = image
            bar.step(f"frame {k + 1}")

        render_turntable(
            scene,
            count,
            size,
            features,
            args.reference,
            shader_dir,
            keep,
            uniform_options=[text.partition("=")[0].strip() for text in args.uniform],
            specialise=args.specialise,
        )
    write(pixels)
    if args.npy:
        write_npy(args.npy, floats)
    return 0
