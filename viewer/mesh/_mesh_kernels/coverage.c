#include "kernels.h"

/* --- the triangles of a frame that can cover a sample -----------------------------------------
 * covering_triangles(positions, wide, order or None, order_wide, centre (3 doubles), extent,
 *                    indices uint32 (F, 3), mvp (16 doubles, row-major), width, height, front,
 *                    snap, out uint32 (F, 3), work (COVERING_WORK_BYTES a row))
 *     -> triangles kept, written to the start of out in their order
 * (extent: the largest |q| of any row; width and height at most MAX_FRAME.)
 * Vertex row i of the GL buffer holds q = float32(p_v - centre), v = order[i] (or i): the
 * values the GL transforms, recomputed here exactly (viewer/mesh/analysis.py interleave).
 * Each is taken to window coordinates in double, x = (c_x / c_w + 1) W / 2 (y likewise),
 * c = mvp (q, 1), with a bound e on how far the GL's own float32 arithmetic can land from it
 * (error_bound). A triangle is dropped only where no GL could draw a fragment of it:
 * - no sample centre (k + 1/2, l + 1/2) of the W x H frame lies in its window box grown by e;
 * - or it is a back face and ``front`` says back faces are culled (+1: counter-clockwise
 *   fronts, -1: clockwise), with an area sign that e cannot flip.
 * A triangle with a vertex that is not safely in front of the eye (c_w <= 2 d_w, d_w the bound
 * on the GL's c_w) is kept, the GL clips it, unless all three are surely behind it
 * (c_w < -2 d_w): then no point of it is in the clip volume, where c_w >= 0. A clipped part of a
 * triangle in front of the eye projects inside the whole. */

/* Relative error allowed each float32 product or sum of the GL's vertex stage: 2^-24 per
 * rounding, 4 terms a row plus the matrix entry's own rounding, doubled. */
#define GL_ROUNDING (10.0 / 16777216.0)
/* snap, the smallest margin any vertex gets, comes from the caller: 4 times the GL's subpixel
 * step (GL_SUBPIXEL_BITS; llvmpipe's 8 bits snap to 1/256 pixel, margin 1/64). */

/* Per vertex row: the first and last sample column (k) and row (l) whose centre lies within e
 * of it, clamped to the frame ([0, W] and [-1, W - 1]: an empty range past either edge), and its
 * window position for the area test. A triangle's box grown by each vertex's own e holds a sample
 * centre exactly where min(first) <= max(last) on both axes. */
typedef struct { int16_t first_k, last_k, first_l, last_l; } SampleRange;
/* first_k of a vertex surely behind the eye (its range the whole frame otherwise, so a triangle
 * reaching in front of the eye is kept): all bits set, so the AND of three is BEHIND only where
 * all three are behind (first_k >= 0 elsewhere). */
#define BEHIND (-1)
#define MAX_FRAME 32767  /* the ranges' int16 (a GL's largest viewport is 16384 or less) */
typedef struct { float x, y, e; } WindowVertex;  /* e: +inf where the vertex is not safely in front */

int mk_covering_work_bytes(void)
{
    return (int)(sizeof(SampleRange) + sizeof(WindowVertex));
}

int mk_covering_max_frame(void)
{
    return MAX_FRAME;
}

/* ceil(t - 1/2) and floor(t - 1/2) clamped to [0, size] and [-1, size - 1], by truncation of
 * non-negative values (no libm calls in the loop). */
static ALWAYS_INLINE int32_t first_centre(double t, double size)
{
    double u = t + 0.5;  /* ceil(t - 1/2) = ceil(u) - 1 */
    u = u < 0.0 ? 0.0 : (u > size + 1.0 ? size + 1.0 : u);
    int32_t f = (int32_t)u, first = f + ((double)f != u) - 1;
    return first < 0 ? 0 : first;
}

static ALWAYS_INLINE int32_t last_centre(double t, double size)
{
    double u = t + 0.5;  /* floor(t - 1/2) = floor(u) - 1 */
    u = u < 0.0 ? 0.0 : (u > size ? size : u);
    return (int32_t)u - 1;
}

/* Every vertex's window position is within e of the GL's, the rounding of each step bounded
 * (2^-24 relative each) and doubled: the clip coordinates (off by at most d_c = GL_ROUNDING
 * (sum_j |m_rj| extent + |m_r3|), d_w alike, extent the largest |q| of the rows: constants of
 * the frame, d_c the larger of x's and y's), the division (1 / (w - d_w) <= 2 / w, as
 * w > 2 d_w), the viewport transform (W / 2 the larger half size), the snap, and the rounding
 * of storing the position as float:
 *   e = 2 (W/2 (2 (d_c + |n| d_w) / w + 2^-23 |n|) + 2^-22 (|x| + W)) + 2^-23 |x| + snap,
 * n the larger |ndc| and x the larger |window| coordinate of the vertex. */
static ALWAYS_INLINE double error_bound(double ndc, double window, double inv_w, const double bound[4])
{
    return bound[0] + (bound[1] + ndc * bound[2]) * inv_w + ndc * bound[3] + window * (5.0 / 8388608.0);
}

/* Rows start..stop of the work arrays (out NULL: no area test, no window positions written);
 * the first row whose order id is outside [0, count), or -1. */
static ALWAYS_INLINE int64_t window_vertices(Coords c, Ids order, int64_t count, int64_t start, int64_t stop,
                                             const double center[3], const double m[16], double d_w,
                                             const double bound[4], double width, double height, SampleRange *range,
                                             WindowVertex *out)
{
    double half_w = 0.5 * width, half_h = 0.5 * height;
    for (int64_t i = start; i < stop; i++) {
        int64_t v = order.data ? id_at(order, i) : i;
        if (outside(v, count))
            return i;
        double q0 = (double)(float)(coord(c, 3 * v) - center[0]);
        double q1 = (double)(float)(coord(c, 3 * v + 1) - center[1]);
        double q2 = (double)(float)(coord(c, 3 * v + 2) - center[2]);
        double cx = m[0] * q0 + m[1] * q1 + m[2] * q2 + m[3];
        double cy = m[4] * q0 + m[5] * q1 + m[6] * q2 + m[7];
        double w = m[12] * q0 + m[13] * q1 + m[14] * q2 + m[15];
        double inv_w = 1.0 / w, nx = cx * inv_w, ny = cy * inv_w;
        double x = (nx + 1.0) * half_w, y = (ny + 1.0) * half_h;
        double n = fabs(nx) > fabs(ny) ? fabs(nx) : fabs(ny), a = fabs(x) > fabs(y) ? fabs(x) : fabs(y);
        double e = error_bound(n, a, inv_w, bound);
        WindowVertex *o = out ? out + i : NULL;
        SampleRange *s = range + i;
        if (!(w > 2.0 * d_w) || !(e < INFINITY) || !(a < INFINITY)) {
            /* not safely in front: its triangles keep every sample, and no area test */
            s->first_k = w < -2.0 * d_w ? BEHIND : 0;
            s->first_l = 0;
            s->last_k = (int16_t)(width - 1);
            s->last_l = (int16_t)(height - 1);
            if (o) {
                o->x = o->y = 0.0f;
                o->e = INFINITY;
            }
            continue;
        }
        s->first_k = first_centre(x - e, width);
        s->last_k = last_centre(x + e, width);
        s->first_l = first_centre(y - e, height);
        s->last_l = last_centre(y + e, height);
        if (o) {
            o->x = (float)x;
            o->y = (float)y;
            o->e = (float)(e * 1.0001);
        }
    }
    return -1;
}

static ALWAYS_INLINE int min3i(int a, int b, int c)
{
    int m = a < b ? a : b;
    return m < c ? m : c;
}

static ALWAYS_INLINE int max3i(int a, int b, int c)
{
    int m = a > b ? a : b;
    return m > c ? m : c;
}

/* Whether the area sign of p q r, each coordinate within its e of the GL's, is surely a back
 * face's: front * A < -2 (2e (|u1| + |v1| + |u2| + |v2|) + 8 e^2), e the largest of the three
 * (each difference is off by at most 2e). */
static ALWAYS_INLINE int surely_back(const WindowVertex *p, const WindowVertex *q, const WindowVertex *r, int front)
{
    double e = p->e > q->e ? p->e : q->e;
    e = e > r->e ? e : r->e;
    double u1 = (double)q->x - p->x, v1 = (double)q->y - p->y;
    double u2 = (double)r->x - p->x, v2 = (double)r->y - p->y;
    double slack = 2.0 * (2.0 * e * (fabs(u1) + fabs(v1) + fabs(u2) + fabs(v2)) + 8.0 * e * e);
    return front * (u1 * v2 - u2 * v1) < -slack;  /* false where e is inf: slack inf or NaN */
}

/* Branch-free: whether a triangle is kept is data, ~random from one to the next. */
static int64_t kept_triangles(const uint32_t *tri, int64_t start, int64_t stop, const SampleRange *range,
                              const WindowVertex *wv, int64_t rows, int front, uint32_t *out, Bad *bad)
{
    int64_t kept = 0;
    for (int64_t f = start; f < stop; f++) {
        uint32_t a = tri[3 * f], b = tri[3 * f + 1], c = tri[3 * f + 2];
        if (a >= rows || b >= rows || c >= rows) {
            bad->triangle = 3 * f;
            return kept;
        }
        const SampleRange *p = range + a, *q = range + b, *r = range + c;
        int keep = (min3i(p->first_k, q->first_k, r->first_k) <= max3i(p->last_k, q->last_k, r->last_k))
                   & (min3i(p->first_l, q->first_l, r->first_l) <= max3i(p->last_l, q->last_l, r->last_l))
                   & ((p->first_k & q->first_k & r->first_k) != BEHIND);
        if (front)
            keep &= !surely_back(wv + a, wv + b, wv + c, front);
        out[3 * kept] = a;
        out[3 * kept + 1] = b;
        out[3 * kept + 2] = c;
        kept += keep;
    }
    return kept;
}

/* The two passes, each split between this thread and one more (the GL's threads wait for the
 * draw meanwhile): rows, then triangles, each half's kept triangles at the start of its own
 * part of out, the second moved up after the first's. */
typedef struct {
    Coords c;
    Ids order;
    int64_t count, rows, faces[2], bad_row;
    const double *center, *m, *bound;
    double d_w, width, height;
    int front;
    const uint32_t *tri;
    uint32_t *out;
    SampleRange *range;
    WindowVertex *wv;
    int64_t kept;
    Bad bad;
} Part;

#define THREAD_MIN_ROWS 65536  /* below this the pass takes less than a thread's start */

static void *vertex_part(void *arg)
{
    Part *p = arg;
    int64_t start = p->faces[0], stop = p->faces[1];  /* here: rows */
    Coords c = p->c;
    Ids o = p->order;
    WindowVertex *wv = p->front ? p->wv : NULL;  /* untouched pages of work cost nothing */
    const double *q = p->center, *m = p->m, *b = p->bound;
    if (c.wide)
        p->bad_row = o.wide ? window_vertices((Coords){c.data, 1}, (Ids){o.data, 1}, p->count, start, stop, q, m,
                                              p->d_w, b, p->width, p->height, p->range, wv)
                            : window_vertices((Coords){c.data, 1}, (Ids){o.data, 0}, p->count, start, stop, q, m,
                                              p->d_w, b, p->width, p->height, p->range, wv);
    else
        p->bad_row = o.wide ? window_vertices((Coords){c.data, 0}, (Ids){o.data, 1}, p->count, start, stop, q, m,
                                              p->d_w, b, p->width, p->height, p->range, wv)
                            : window_vertices((Coords){c.data, 0}, (Ids){o.data, 0}, p->count, start, stop, q, m,
                                              p->d_w, b, p->width, p->height, p->range, wv);
    return NULL;
}

static void *triangle_part(void *arg)
{
    Part *p = arg;
    p->kept = kept_triangles(p->tri, p->faces[0], p->faces[1], p->range, p->wv, p->rows, p->front,
                             p->out + 3 * p->faces[0], &p->bad);
    return NULL;
}

/* fn over [0, total) in two halves, the second in a thread of its own where worth one. */
static void in_halves(void *(*fn)(void *), Part parts[2], int64_t total, int threaded)
{
    int64_t middle = threaded ? total / 2 : total;
    parts[0].faces[0] = 0, parts[0].faces[1] = middle;
    parts[1].faces[0] = middle, parts[1].faces[1] = total;
    mk_thread thread;
    int started = threaded && mk_thread_start(&thread, fn, &parts[1]) == 0;
    fn(&parts[0]);
    if (started)
        mk_thread_join(&thread);
    else if (middle < total)
        fn(&parts[1]);
}

PyObject *mk_covering_triangles(PyObject *self, PyObject *args)
{
    Py_buffer pos, tri, out, work;
    PyObject *order_obj;
    int wide, order_wide, front;
    double center[3], m[16], width, height, extent, snap;
    if (!PyArg_ParseTuple(args, "y*iOi(ddd)dy*(dddddddddddddddd)ddidw*w*", &pos, &wide, &order_obj, &order_wide,
                          &center[0], &center[1], &center[2], &extent, &tri, &m[0], &m[1], &m[2], &m[3], &m[4], &m[5],
                          &m[6], &m[7], &m[8], &m[9], &m[10], &m[11], &m[12], &m[13], &m[14], &m[15], &width,
                          &height, &front, &snap, &out, &work))
        return NULL;
    Py_buffer order_buf = {0};
    int has_order = order_obj != Py_None;
    PyObject *result = NULL;
    if (has_order && PyObject_GetBuffer(order_obj, &order_buf, PyBUF_C_CONTIGUOUS) < 0)
        goto release;
    /* the constants of error_bound */
    double d[4];
    for (int r = 0; r < 4; r++)
        d[r] = GL_ROUNDING * ((fabs(m[4 * r]) + fabs(m[4 * r + 1]) + fabs(m[4 * r + 2])) * extent + fabs(m[4 * r + 3]));
    double half = 0.5 * (width > height ? width : height), d_c = d[0] > d[1] ? d[0] : d[1];
    double bound[4] = {snap + 4.0 * half / 4194304.0, 4.0 * half * d_c, 4.0 * half * d[3],
                       2.0 * half / 8388608.0};
    Coords c = {pos.buf, wide};
    Ids order = {has_order ? order_buf.buf : NULL, order_wide};
    int64_t count = rows_of(&pos, wide);
    int64_t rows = has_order ? order_buf.len / (order_wide ? 8 : 4) : count;
    int64_t face_count = tri.len / 12;
    if (!(width >= 1 && width <= MAX_FRAME && height >= 1 && height <= MAX_FRAME)) {
        PyErr_Format(PyExc_ValueError, "frame size must lie in [1, %d]", MAX_FRAME);
        goto release;
    }
    if (front < -1 || front > 1 || !(snap >= 0.0)) {
        PyErr_SetString(PyExc_ValueError, "front must be -1, 0 or 1, and snap at least 0");
        goto release;
    }
    if (out.len < tri.len) {
        PyErr_SetString(PyExc_ValueError, "out must hold as many triangles as indices");
        goto release;
    }
    if (work.len < rows * (Py_ssize_t)(sizeof(WindowVertex) + sizeof(SampleRange))) {
        PyErr_SetString(PyExc_ValueError, "work must hold COVERING_WORK_BYTES per vertex row");
        goto release;
    }
    /* the work rows come from the caller, kept from frame to frame: fresh pages would cost a
     * fault each, as much as the pass */
    SampleRange *range = work.buf;
    WindowVertex *wv = (WindowVertex *)(range + rows);
    Part part = {c, order, count, rows, {0, 0}, -1, center, m, bound, d[3], width, height, front, tri.buf, out.buf,
                 range, wv, 0, {-1, -1}};
    Part parts[2] = {part, part};
    int threaded = rows >= THREAD_MIN_ROWS;
    int64_t kept = 0, bad_order = -1;
    Bad bad = {-1, -1};
    Py_BEGIN_ALLOW_THREADS
    in_halves(vertex_part, parts, rows, threaded);
    bad_order = parts[0].bad_row >= 0 ? parts[0].bad_row : parts[1].bad_row;
    if (bad_order < 0) {
        in_halves(triangle_part, parts, face_count, threaded);
        bad = parts[0].bad.triangle >= 0 ? parts[0].bad : parts[1].bad;
        kept = parts[0].kept;
        memmove((uint32_t *)out.buf + 3 * kept, (uint32_t *)out.buf + 3 * parts[1].faces[0],
                (size_t)parts[1].kept * 12);
        kept += parts[1].kept;
    }
    Py_END_ALLOW_THREADS
    if (bad_order >= 0)
        PyErr_Format(PyExc_ValueError, "vertex order ids must lie in [0, %lld): row %lld's is outside",
                     (long long)count, (long long)bad_order);
    else if (bad.triangle >= 0)
        mk_raise_bad(bad, rows);
    else
        result = PyLong_FromLongLong(kept);
release:
    if (has_order && order_buf.buf)
        PyBuffer_Release(&order_buf);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&tri);
    PyBuffer_Release(&out);
    PyBuffer_Release(&work);
    return result;
}
