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


def detach_current_egl():
    """Make no EGL context current on this thread (it is not destroyed) and return a
    function that makes it current again; a no-op pair where none is current.

    A window's GLX context cannot be made current while an EGL context is: Mesa fails
    the GLX MakeCurrent with an X BadAccess error, which ends the process. A process that
    rendered headless before opening the viewer (a notebook, the test suite) needs this.
    """
    import ctypes

    try:
        egl = ctypes.CDLL("libEGL.so.1")
    except OSError:
        return lambda: None
    for name in ("eglGetCurrentContext", "eglGetCurrentDisplay", "eglGetCurrentSurface"):
        getattr(egl, name).restype = ctypes.c_void_p
    egl.eglGetCurrentSurface.argtypes = [ctypes.c_int]
    egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
    egl.eglMakeCurrent.restype = ctypes.c_uint
    context = egl.eglGetCurrentContext()
    if not context:
        return lambda: None
    display = egl.eglGetCurrentDisplay()
    draw, read = egl.eglGetCurrentSurface(0x3059), egl.eglGetCurrentSurface(0x305A)  # EGL_DRAW, EGL_READ
    egl.eglMakeCurrent(display, None, None, None)

    def reattach() -> None:
        egl.eglMakeCurrent(display, draw, read, context)

    return reattach
