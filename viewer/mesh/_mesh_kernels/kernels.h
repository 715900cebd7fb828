/* Shared by the files of viewer/mesh/_mesh_kernels/, the C passes over a big mesh that
 * viewer/mesh/analysis.py and viewer/io/mesh_readers.py wrap (their docstrings give the
 * definitions): NumPy arrays arrive through the buffer protocol, C-contiguous, with their
 * element widths passed alongside (checked by the wrappers). The GIL is released while a pass
 * runs, so a loading or analysis thread leaves the window drawing.
 *
 * Vertex ids are below 2^31 (a mesh with more vertices would not fit in memory): ids are
 * int32 inside, and every work array is sized per vertex or per directed edge.
 * Arithmetic is double, in the order the docstrings state; compiled with -ffp-contract=off
 * (MSVC: /fp:precise) so no fused multiply-add changes a rounding from one machine to the next:
 * viewer/mesh_kernels_numpy.py, the same passes in NumPy, gives the same bits.
 * Only Python's limited API (3.11) is used (setup.py defines Py_LIMITED_API): one abi3 build
 * serves every later Python. GCC, Clang and MSVC: the compiler-specific parts are the macros
 * below. */
#ifndef MESH_KERNELS_H
#define MESH_KERNELS_H
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#if defined(_MSC_VER)
#define ALWAYS_INLINE __forceinline
#elif defined(__GNUC__) || defined(__clang__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

/* A hint that *p is about to be written (the weld's hash-table probes): a no-op where the
 * compiler has no such hint. */
#if defined(__GNUC__) || defined(__clang__)
#define PREFETCH_FOR_WRITE(p) __builtin_prefetch((p), 1)
#elif defined(_MSC_VER) && (defined(_M_X64) || defined(_M_IX86))
#include <xmmintrin.h>
#define PREFETCH_FOR_WRITE(p) _mm_prefetch((const char *)(p), _MM_HINT_T0)
#else
#define PREFETCH_FOR_WRITE(p) ((void)(p))
#endif

/* One more thread for a pass's second half (coverage.c): POSIX threads or Windows threads,
 * the two calls a pass needs. mk_thread_start returns 0 when the thread runs; where it cannot
 * start, the caller runs the work itself. */
#if defined(_WIN32)
#define WIN32_LEAN_AND_MEAN
#include <windows.h>
#include <process.h>
typedef struct { HANDLE handle; void *(*fn)(void *); void *arg; } mk_thread;
static inline unsigned __stdcall mk_thread_entry(void *t)
{
    ((mk_thread *)t)->fn(((mk_thread *)t)->arg);
    return 0;
}
static inline int mk_thread_start(mk_thread *t, void *(*fn)(void *), void *arg)
{
    t->fn = fn, t->arg = arg;
    t->handle = (HANDLE)_beginthreadex(NULL, 0, mk_thread_entry, t, 0, NULL);
    return t->handle ? 0 : -1;
}
static inline void mk_thread_join(mk_thread *t)
{
    WaitForSingleObject(t->handle, INFINITE);
    CloseHandle(t->handle);
}
#else
#include <pthread.h>
typedef struct { pthread_t handle; } mk_thread;
static inline int mk_thread_start(mk_thread *t, void *(*fn)(void *), void *arg)
{
    return pthread_create(&t->handle, NULL, fn, arg);
}
static inline void mk_thread_join(mk_thread *t)
{
    pthread_join(t->handle, NULL);
}
#endif

/* Read-only views: float32 or float64 coordinates (V, 3), int32 or int64 ids. */
typedef struct { const void *data; int wide; } Coords;
typedef struct { const void *data; int wide; } Ids;

/* Rows of 3 elements, 8 bytes each if wide else 4, in a buffer. */
static inline int64_t rows_of(const Py_buffer *b, int wide)
{
    return b->len / (3 * (wide ? 8 : 4));
}

static ALWAYS_INLINE double coord(Coords c, int64_t i)
{
    return c.wide ? ((const double *)c.data)[i] : (double)((const float *)c.data)[i];
}

static ALWAYS_INLINE int64_t id_at(Ids x, int64_t i)
{
    return x.wide ? ((const int64_t *)x.data)[i] : (int64_t)((const int32_t *)x.data)[i];
}

/* Ids are checked as the first pass over the faces reads them (no pass of their own): the
 * position of the first id outside [0, count), or of the first weld entry outside it, stops
 * the pass and raises ValueError. */
typedef struct { int64_t triangle, weld; } Bad;

static ALWAYS_INLINE int outside(int64_t id, int64_t count)
{
    return (uint64_t)id >= (uint64_t)count;
}

/* Raise ValueError for the first bad id found (module.c). */
PyObject *mk_raise_bad(Bad bad, int64_t count);
/* The first vertex whose weld entry is outside [0, count), or -1 (module.c). */
int64_t mk_first_outside_weld(const int32_t *weld_of, int64_t count);

/* Calls fn(c, faces, ...) with the two element widths as constants: the always-inline passes
 * below are compiled once per combination (float32/float64 x int32/int64), each a tight loop. */
#define DISPATCH(fn, c, faces, ...)                                                                    \
    do {                                                                                               \
        if ((c).wide)                                                                                  \
            (faces).wide ? fn((Coords){(c).data, 1}, (Ids){(faces).data, 1}, __VA_ARGS__)              \
                         : fn((Coords){(c).data, 1}, (Ids){(faces).data, 0}, __VA_ARGS__);             \
        else                                                                                           \
            (faces).wide ? fn((Coords){(c).data, 0}, (Ids){(faces).data, 1}, __VA_ARGS__)              \
                         : fn((Coords){(c).data, 0}, (Ids){(faces).data, 0}, __VA_ARGS__);             \
    } while (0)

/* (p1 - p0) x (p2 - p0) of face f, p relative to `origin` (double). */
static ALWAYS_INLINE void corner_normal(Coords c, int64_t i0, int64_t i1, int64_t i2, const double origin[3],
                                         double n[3])
{
    double p0[3], e1[3], e2[3];
    for (int k = 0; k < 3; k++) {
        p0[k] = coord(c, 3 * i0 + k) - origin[k];
        e1[k] = (coord(c, 3 * i1 + k) - origin[k]) - p0[k];
        e2[k] = (coord(c, 3 * i2 + k) - origin[k]) - p0[k];
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

static ALWAYS_INLINE void face_normal(Coords c, Ids faces, int64_t f, const double origin[3], double n[3])
{
    corner_normal(c, id_at(faces, 3 * f), id_at(faces, 3 * f + 1), id_at(faces, 3 * f + 2), origin, n);
}

static ALWAYS_INLINE double length3(const double v[3])
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* The module's functions, one file per subject. */
PyObject *mk_bounds(PyObject *self, PyObject *args);
PyObject *mk_weld(PyObject *self, PyObject *args);
PyObject *mk_vertex_normals(PyObject *self, PyObject *args);
PyObject *mk_interleave(PyObject *self, PyObject *args);
PyObject *mk_encloses_volume(PyObject *self, PyObject *args);
PyObject *mk_coherent_order(PyObject *self, PyObject *args);
PyObject *mk_obj_counts(PyObject *self, PyObject *args);
PyObject *mk_obj_fill(PyObject *self, PyObject *args);
PyObject *mk_covering_triangles(PyObject *self, PyObject *args);
int mk_covering_work_bytes(void);  /* work bytes covering_triangles needs per vertex row */
int mk_covering_max_frame(void);   /* its largest frame width or height */

#endif
