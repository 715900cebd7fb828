"""``viewer.render``: one frame of anything :func:`viewer.inputs.as_scene` accepts, with the
options the command line's ``render`` has (and no internals: programs and feature sets stay
inside the renderer)."""

from __future__ import annotations

import numpy as np

from .. import rules
from ..errors import ViewerError
from ..features import DEFAULT_SPECIALISE, check_specialise
from ..scene import MAX_IMAGE_SIZE, SHADING_MODES, SPECULAR_MODELS


def render(
    x,
    size=None,
    *,
    specular: str | None = None,
    shading: str | None = None,
    term: str | None = None,
    exposure: float | None = None,
    tonemap: str | None = None,
    reference: bool = False,
    driver: str | None = None,
    shader_dir: str | None = None,
    specialise: str = DEFAULT_SPECIALISE,
) -> np.ndarray:
    """Render ``x`` (a Scene, a scene or mesh path, a trimesh object, (V, F[, N, C]) arrays) once.

    Returns the contract's float32 (H, W, 4) frame: linear L_e, alpha = coverage, row 0 on
    top; or, when ``exposure`` (stops) or ``tonemap`` (clamp | reinhard | aces) is given, the
    8-bit picture the PNG of ``render -o`` holds, ``to_srgb8(frame, exposure, tonemap)``.

    ``size`` (w, h): the image size (default: the scene's ``[render] size``). ``specular``
    phong | blinn and ``shading`` fragment | vertex override the scene's; ``term`` draws one
    term of L_o (ambient | diffuse | specular | light:N). ``reference``: the NumPy float64
    reference instead of OpenGL. ``driver``: the headless OpenGL (auto | llvmpipe | softpipe,
    as ``--driver``). ``shader_dir``: shaders from DIR, as ``--shader-dir``. ``specialise``:
    object (each object's own effects compiled, the default) | scene (the scene's union for
    every object), as ``--specialise``; the image is the same.
    """
    check_specialise(specialise)  # a ViewerError naming the option, before any work
    scene, features = prepare(x, size, specular, shading, term)
    size = None if size is None else tuple(size)
    if reference:
        from .. import reference as numpy_reference

        image = numpy_reference.render(scene, size=size, features=features, specialise=specialise)
    else:
        from ..renderer import HeadlessRenderer

        with HeadlessRenderer(
            shader_dir=shader_dir, expected_frames=1, driver=driver, specialise=specialise
        ) as renderer:
            image = renderer.render(scene, size=size, features=features)
    if exposure is None and tonemap is None:
        return image
    from ..io.images import to_srgb8

    return to_srgb8(image, 0.0 if exposure is None else exposure, tonemap or "clamp")


def prepare(x, size=None, specular: str | None = None, shading: str | None = None, term: str | None = None):
    """(scene, features) for rendering ``x`` with the public options, each checked (a
    ViewerError naming the option); the viewer_snapshot plugin renders through it too."""
    from ..features import derive_features
    from ..inputs import as_scene

    for name, value, options in (("specular", specular, SPECULAR_MODELS), ("shading", shading, SHADING_MODES)):
        if value is not None:
            try:
                rules.choice(value, options)
            except rules.RuleError as exc:
                raise ViewerError(f"{name}: {exc}") from None
    if size is not None:
        try:
            size = rules.image_size(list(size) if isinstance(size, tuple) else size, MAX_IMAGE_SIZE)
        except rules.RuleError as exc:
            raise ViewerError(f"size: {exc}") from None
    scene = as_scene(x, size)
    return scene, derive_features(scene, specular=specular, shading=shading, term=term)
