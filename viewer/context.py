"""OpenGL context creation: the one module that makes contexts.

Headless contexts come from EGL (Mesa's llvmpipe on machines without a GPU);
the desktop app's window context comes from glfw in ``viewer.app``, which
hands it to :func:`wrap_current_context`.
"""

from __future__ import annotations

from .errors import ContextError

REQUIRED_GL = 330

_SETUP_HINT = "install Mesa's EGL and GL drivers (Debian: apt-get install libegl1 libgl1-mesa-dri)"


def check_version(ctx) -> None:
    if ctx.version_code < REQUIRED_GL:
        version = ctx.info.get("GL_VERSION", ctx.version_code)
        ctx.release()
        raise ContextError(f"OpenGL {REQUIRED_GL // 100}.{REQUIRED_GL % 100 // 10} core is required, "
                           f"this driver offers {version}")


def create_headless_context():
    """A standalone OpenGL 3.3+ core context through EGL; raises :class:`ContextError`."""
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - a broken install
        raise ContextError(f"moderngl is not installed ({exc}); run: pip install .") from None
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=REQUIRED_GL)
    except Exception as exc:  # glcontext raises plain Exceptions with the EGL error
        message = " ".join(str(exc).split()) or type(exc).__name__
        if "eglCreateContext" in message:  # a display and driver exist, but not GL 3.3 core
            raise ContextError(f"the EGL driver offers no OpenGL 3.3 core context ({message}); "
                               f"OpenGL 3.3 or newer is required") from None
        raise ContextError(f"cannot create a headless OpenGL context through EGL ({message}); {_SETUP_HINT}") from None
    check_version(ctx)
    return ctx


def wrap_current_context():
    """The context current on this thread (a glfw window's), as a moderngl Context."""
    import moderngl

    ctx = moderngl.create_context(require=REQUIRED_GL)
    check_version(ctx)
    return ctx
