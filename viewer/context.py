"""OpenGL context creation: the one module that makes contexts.

Headless contexts come from the first backend that gives OpenGL 3.3 core, tried in the
order of :func:`headless_backends`: EGL (no display needed; Mesa's llvmpipe on machines
without a GPU), then the platform's own standalone context: GLX on the X display in
$DISPLAY, CGL on macOS, WGL on Windows (docs/drivers.md). The desktop app's window context
comes from glfw in ``viewer.app``, which hands it to :func:`wrap_current_context`.

Which OpenGL renders headless frames is a choice (:data:`DRIVER_ENV`, or the ``driver``
argument): ``auto`` is whatever EGL offers first (a GPU where there is one); ``llvmpipe``
and ``softpipe`` are Mesa's two CPU drivers (an LLVM JIT and an interpreter), reached
through Mesa's software EGL device with ``GALLIUM_DRIVER``. Mesa reads that variable once,
when an EGL display is initialised, so both cannot be live at once in one process: a
switch re-initialises the display, and is refused while a context made here is alive
(``auto`` then takes the driver those contexts run on).
"""

from __future__ import annotations

import ctypes
import os
import platform
import weakref

from .errors import ContextError

REQUIRED_GL = 330
DRIVER_ENV = "VIEWER_GL_DRIVER"
SOFTWARE_DRIVERS = ("llvmpipe", "softpipe")
DRIVERS = ("auto",) + SOFTWARE_DRIVERS

# The libraries glcontext opens (named, so it need not run ldconfig to find them), unless
# $GLCONTEXT_LINUX_LIBGL / $GLCONTEXT_LINUX_LIBEGL name others.
_LIBGL = "libGL.so.1"
_LIBEGL = "libEGL.so.1"
_SETUP_HINT = "install Mesa's EGL and GL drivers (Debian: apt-get install libegl1 libgl1-mesa-dri)"
_EGL_EXTENSIONS = 0x3055
_EGL_PLATFORM_DEVICE = 0x313F
_EGL_SOFTWARE_DEVICE = "EGL_MESA_device_software"

# Per EGL device index: (the GALLIUM_DRIVER its display was initialised with, the driver it
# runs), and the live contexts made on it here (a re-initialisation would destroy them).
_display_driver: dict[int, tuple[str | None, str]] = {}
_live: dict[int, weakref.WeakSet] = {}
_backend_of: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # context -> backend name


def check_version(ctx) -> None:
    if ctx.version_code < REQUIRED_GL:
        version = ctx.info.get("GL_VERSION", ctx.version_code)
        ctx.release()
        raise ContextError(
            f"OpenGL {REQUIRED_GL // 100}.{REQUIRED_GL % 100 // 10} core is required, this driver offers {version}"
        )


def requested_driver(driver: str | None = None) -> str:
    """``driver``, else $VIEWER_GL_DRIVER, else ``auto``; one of :data:`DRIVERS`."""
    name = (driver or os.environ.get(DRIVER_ENV) or "auto").strip().lower()
    if name not in DRIVERS:
        where = "driver" if driver else DRIVER_ENV
        raise ContextError(f"{where}: unknown OpenGL driver {name!r} (choose {', '.join(DRIVERS)})")
    return name


def create_headless_context(driver: str | None = None, require: int = REQUIRED_GL):
    """A standalone OpenGL core context of version ``require`` or newer (410: 4.1, all macOS
    offers) on ``driver`` (see :func:`requested_driver`), from the first backend of
    :func:`headless_backends` that gives one; raises :class:`ContextError` naming every
    backend tried and why each failed."""
    try:
        import moderngl  # noqa: F401
    except ImportError as exc:  # pragma: no cover - a broken install
        raise ContextError(f"moderngl is not installed ({exc}); run: pip install .") from None
    name = requested_driver(driver)
    failures, too_old = [], False
    for backend in headless_backends():
        try:
            ctx = _create_egl(name, require) if backend == "egl" else _create_platform(backend, name, require)
        except _BackendFailed as failed:
            failures.append(f"{backend.upper()}: {failed}")
            too_old = too_old or failed.too_old
            continue
        _backend_of[ctx] = backend
        return ctx
    tried = "; ".join(failures)
    if too_old:  # a driver exists, but not this version's core profile
        version = f"{require // 100}.{require % 100 // 10}"
        raise ContextError(f"no OpenGL {version} core context (tried {tried}); OpenGL {version} or newer is required")
    raise ContextError(f"cannot create a headless OpenGL context (tried {tried}); {_SETUP_HINT}")


def headless_backends(system: str | None = None) -> list[str]:
    """The backends :func:`create_headless_context` tries, in order: EGL everywhere (no display
    needed; Linux only in practice), then the platform's own: GLX on the X display in $DISPLAY
    (Linux, glcontext's x11 backend), CGL on macOS, WGL on Windows (moderngl's default backend)."""
    system = (system or platform.system()).lower()
    if system.startswith("darwin"):
        return ["egl", "cgl"]
    if system.startswith(("windows", "cygwin", "msys")):
        return ["egl", "wgl"]
    return ["egl", "glx"]


def context_backend(ctx) -> str:
    """The backend that made ``ctx`` here (egl, glx, cgl, wgl), or ``window`` for a context wrapped
    from the current one (a glfw window's)."""
    return _backend_of.get(ctx, "window")


def egl_library() -> str:
    """The libEGL glcontext opens: $GLCONTEXT_LINUX_LIBEGL (glcontext reads it too), else libEGL.so.1."""
    return os.environ.get("GLCONTEXT_LINUX_LIBEGL") or _LIBEGL


class _BackendFailed(Exception):
    """One backend gave no context; ``too_old``: it gave a driver, but below GL 3.3 core."""

    def __init__(self, message: str, too_old: bool = False):
        super().__init__(message)
        self.too_old = too_old


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _create_egl(name: str, require: int):
    import moderngl

    options, device, gallium = {}, None, os.environ.get("GALLIUM_DRIVER")
    if name in SOFTWARE_DRIVERS:
        device, gallium = _software_device(), name
        if device is not None:
            options["device_index"] = device
    key = device if device is not None else int(os.environ.get("GLCONTEXT_DEVICE_INDEX", 0) or 0)
    _prepare_display(key, name, gallium)
    saved = os.environ.get("GALLIUM_DRIVER")
    try:
        # Set only while the display is made: windows (GLX) and child processes keep their own.
        _set_env("GALLIUM_DRIVER", gallium)
        ctx = moderngl.create_standalone_context(
            backend="egl", require=require, libgl=_LIBGL, libegl=egl_library(), **options
        )
    except Exception as exc:  # glcontext raises plain Exceptions with the EGL error
        message = _one_line(exc)
        # eglCreateContext failing: a display and driver exist, but not GL 3.3 core
        raise _BackendFailed(message, too_old="eglCreateContext" in message) from None
    finally:
        _set_env("GALLIUM_DRIVER", saved)
    _check_version(ctx, require)
    _display_driver.setdefault(key, (gallium, driver_name(ctx)))  # what the display was made with
    _check_driver(ctx, name)
    _live.setdefault(key, weakref.WeakSet()).add(ctx)
    return ctx


def _create_platform(backend: str, name: str, require: int):
    """A standalone context from moderngl's default backend: glcontext's x11 (GLX, a hidden
    window on $DISPLAY), darwin (CGL) or wgl (WGL)."""
    import moderngl

    if backend == "glx" and not os.environ.get("DISPLAY"):
        raise _BackendFailed("no X display (DISPLAY is not set)")
    saved = os.environ.get("GALLIUM_DRIVER")
    try:
        if name in SOFTWARE_DRIVERS:
            _set_env("GALLIUM_DRIVER", name)  # Mesa reads it when the X display's screen is made
        ctx = moderngl.create_standalone_context(require=require)
    except Exception as exc:  # glcontext: plain Exceptions; moderngl: ValueError below `require`
        message = _one_line(exc)
        raise _BackendFailed(message, too_old="glXCreateContext" in message or "Requested OpenGL" in message) from None
    finally:
        _set_env("GALLIUM_DRIVER", saved)
    _check_version(ctx, require)
    _check_driver(ctx, name)
    return ctx


def _check_version(ctx, require: int) -> None:
    if ctx.version_code < require:
        version = ctx.info.get("GL_VERSION", ctx.version_code)
        ctx.release()
        raise _BackendFailed(f"this driver offers OpenGL {version}", too_old=True)


def _check_driver(ctx, name: str) -> None:
    renderer = ctx.info.get("GL_RENDERER", "")
    if name in SOFTWARE_DRIVERS and not renderer.startswith(name):
        ctx.release()
        raise ContextError(f"OpenGL driver {name} requested, the context runs {renderer!r}")


def driver_name(ctx) -> str:
    """The driver's short name, the renderer string's first word: llvmpipe, softpipe, NVIDIA..."""
    return (ctx.info.get("GL_RENDERER", "").split() or ["unknown"])[0]


def describe_renderer(ctx) -> str:
    """One line naming the OpenGL in use: renderer, version and vendor, as the driver reports them."""
    info = ctx.info
    return (
        f"{info.get('GL_RENDERER', '?')} | OpenGL {info.get('GL_VERSION', ctx.version_code)} "
        f"| {info.get('GL_VENDOR', '?')}"
    )


def info_line(ctx, policy=None, backend: str | None = None) -> str:
    """The one line ``render --info`` prints, a field for each fact: the OpenGL in use
    (:func:`describe_renderer`), the context backend (:func:`context_backend`), and the render
    policy in force where one is given:
    "renderer: llvmpipe (...) | OpenGL 4.5 ... | Mesa/X.org | backend: egl | policy: software"."""
    fields = {"renderer": describe_renderer(ctx), "backend": backend or context_backend(ctx)}
    if policy is not None:
        fields["policy"] = policy.name
    return " | ".join(f"{name}: {value}" for name, value in fields.items())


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
    try:
        egl = ctypes.CDLL(egl_library())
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


def _set_env(name: str, value: str | None) -> None:
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = value


def _egl():
    egl = ctypes.CDLL(egl_library())
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    return egl


def _egl_devices() -> list[tuple[ctypes.c_void_p, str]]:
    """(device, extension string) for each EGL device, in the order glcontext indexes them."""
    try:
        egl = _egl()
    except OSError:
        return []
    query_address = egl.eglGetProcAddress(b"eglQueryDevicesEXT")
    string_address = egl.eglGetProcAddress(b"eglQueryDeviceStringEXT")
    if not query_address or not string_address:
        return []
    query = ctypes.CFUNCTYPE(
        ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_int)
    )(query_address)
    describe = ctypes.CFUNCTYPE(ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int)(string_address)
    devices, count = (ctypes.c_void_p * 32)(), ctypes.c_int(0)
    if not query(32, devices, ctypes.byref(count)):
        return []
    return [(devices[i], (describe(devices[i], _EGL_EXTENSIONS) or b"").decode()) for i in range(count.value)]


def _software_device() -> int | None:
    """The index of Mesa's software EGL device (where GALLIUM_DRIVER applies), if listed."""
    for index, (_, extensions) in enumerate(_egl_devices()):
        if _EGL_SOFTWARE_DEVICE in extensions.split():
            return index
    return None


def _prepare_display(device: int, name: str, gallium: str | None) -> None:
    """Re-initialise device ``device``'s EGL display when ``name`` asks for another driver than
    it runs (eglTerminate: Mesa makes a new screen, reading GALLIUM_DRIVER, at the next
    eglInitialize). ``auto`` keeps the display while contexts live on it."""
    if device not in _display_driver:
        return
    made_with, running = _display_driver[device]
    live = [c for c in _live.get(device, ()) if not isinstance(c.mglo, _invalid_object())]
    if name == running or (name == "auto" and (live or made_with == gallium)):
        return
    if live:
        raise ContextError(
            f"{DRIVER_ENV}: this process's EGL display runs {running} with {len(live)} "
            f"live context(s); release them before switching to {name}"
        )
    devices = _egl_devices()
    egl = _egl()
    address = egl.eglGetProcAddress(b"eglGetPlatformDisplayEXT")
    if device < len(devices) and address:
        get_display = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p)(address)
        display = get_display(_EGL_PLATFORM_DEVICE, devices[device][0], None)
        egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4
        egl.eglTerminate.argtypes = [ctypes.c_void_p]
        if display:
            egl.eglMakeCurrent(display, None, None, None)
            egl.eglTerminate(display)
    del _display_driver[device]


def _invalid_object():
    import moderngl

    return moderngl.InvalidObject
