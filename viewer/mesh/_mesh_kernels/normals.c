/* The bounding box, the weld, the vertex normals and the vertex buffer's rows. */
#include "kernels.h"

/* The bits of coordinate i with -0.0 made +0.0 (equal positions weld, whatever the sign of 0). */
static ALWAYS_INLINE uint64_t coord_bits(Coords c, int64_t i)
{
    if (c.wide) {
        uint64_t b;
        memcpy(&b, (const double *)c.data + i, 8);
        return b == 0x8000000000000000ULL ? 0 : b;
    }
    uint32_t b;
    memcpy(&b, (const float *)c.data + i, 4);
    return b == 0x80000000U ? 0 : b;
}

static inline uint64_t mix64(uint64_t h)
{
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return h;
}

static ALWAYS_INLINE uint64_t position_hash(Coords c, int64_t v)
{
    return mix64(coord_bits(c, 3 * v) * 0x9E3779B97F4A7C15ULL
                 ^ mix64(coord_bits(c, 3 * v + 1) + 0xC2B2AE3D27D4EB4FULL)
                 ^ (coord_bits(c, 3 * v + 2) * 0x165667B19E3779F9ULL));
}

static ALWAYS_INLINE int same_position(Coords c, int64_t a, int64_t b)
{
    return coord_bits(c, 3 * a) == coord_bits(c, 3 * b) && coord_bits(c, 3 * a + 1) == coord_bits(c, 3 * b + 1)
           && coord_bits(c, 3 * a + 2) == coord_bits(c, 3 * b + 2);
}

static ALWAYS_INLINE void bounds_of(Coords c, int64_t count, double lo[3], double hi[3])
{
    if (count == 0)
        return;
    for (int k = 0; k < 3; k++)
        lo[k] = hi[k] = coord(c, k);
    for (int64_t v = 1; v < count; v++)
        for (int k = 0; k < 3; k++) {
            double x = coord(c, 3 * v + k);
            lo[k] = x < lo[k] ? x : lo[k];
            hi[k] = x > hi[k] ? x : hi[k];
        }
}

/* bounds(positions, wide) -> ((min x, y, z), (max x, y, z)); no vertices: zeros. */
PyObject *mk_bounds(PyObject *self, PyObject *args)
{
    Py_buffer pos;
    int wide;
    if (!PyArg_ParseTuple(args, "y*i", &pos, &wide))
        return NULL;
    Coords c = {pos.buf, wide};
    int64_t count = rows_of(&pos, wide);
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    Py_BEGIN_ALLOW_THREADS
    if (wide)
        bounds_of((Coords){c.data, 1}, count, lo, hi);
    else
        bounds_of((Coords){c.data, 0}, count, lo, hi);
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&pos);
    return Py_BuildValue("(ddd)(ddd)", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
}

/* weld(positions, wide, out int32, hash_mask) : out[v] = the smallest index at v's position.
 * Open addressing over a table of 2^k >= 2V slots (index + 1; 0 is empty), filled in index
 * order, so the first vertex found at a position is the smallest. Slots are prefetched a block
 * ahead: the probes of a big mesh are cache misses, and their latencies then overlap.
 * hash_mask keeps bits of the hash (all of them but in tests, which force collisions). */
#define WELD_BLOCK 32

PyObject *mk_weld(PyObject *self, PyObject *args)
{
    Py_buffer pos, out;
    int wide;
    unsigned long long hash_mask;
    if (!PyArg_ParseTuple(args, "y*iw*K", &pos, &wide, &out, &hash_mask))
        return NULL;
    Coords c = {pos.buf, wide};
    int64_t count = rows_of(&pos, wide);
    int32_t *weld_out = out.buf;
    uint64_t size = 16;
    while (size < 2 * (uint64_t)count)
        size <<= 1;
    uint32_t *table = calloc(size, sizeof(uint32_t));
    if (table == NULL) {
        PyBuffer_Release(&pos);
        PyBuffer_Release(&out);
        return PyErr_NoMemory();
    }
    uint64_t mask = size - 1;
    Py_BEGIN_ALLOW_THREADS
    uint64_t slots[WELD_BLOCK];
    for (int64_t first = 0; first < count; first += WELD_BLOCK) {
        int64_t n = count - first < WELD_BLOCK ? count - first : WELD_BLOCK;
        for (int64_t k = 0; k < n; k++) {
            slots[k] = (position_hash(c, first + k) & hash_mask) & mask;
            PREFETCH_FOR_WRITE(table + slots[k]);
        }
        for (int64_t k = 0; k < n; k++) {
            int64_t v = first + k;
            uint64_t slot = slots[k];
            for (;;) {
                uint32_t held = table[slot];
                if (held == 0) {
                    table[slot] = (uint32_t)(v + 1);
                    weld_out[v] = (int32_t)v;
                    break;
                }
                if (same_position(c, held - 1, v)) {
                    weld_out[v] = (int32_t)(held - 1);
                    break;
                }
                slot = (slot + 1) & mask;
            }
        }
    }
    Py_END_ALLOW_THREADS
    free(table);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&out);
    Py_RETURN_NONE;
}

static ALWAYS_INLINE void accumulate_normals(Coords c, Ids faces, const int32_t *weld_of, int64_t count,
                                             int64_t first, int64_t last, double degenerate_length, double *sum,
                                             unsigned char *state, int64_t *degenerate_faces, Bad *bad)
{
    const double origin[3] = {0, 0, 0};
    int64_t degenerate = 0;
    for (int64_t f = first; f < last; f++) {
        int64_t i[3];
        for (int k = 0; k < 3; k++) {
            i[k] = id_at(faces, 3 * f + k);
            if (outside(i[k], count)) {
                bad->triangle = 3 * f + k;
                return;
            }
        }
        double n[3];
        corner_normal(c, i[0], i[1], i[2], origin, n);
        degenerate += length3(n) <= degenerate_length;
        for (int k = 0; k < 3; k++) {
            int32_t w = weld_of[i[k]];
            double *s = sum + 3 * (int64_t)w;
            s[0] += n[0];
            s[1] += n[1];
            s[2] += n[2];
            state[w] = 1;
        }
    }
    *degenerate_faces += degenerate;
}

/* Sums that vanished (state 2) take the unit normal of the last face at their vertex. Rare:
 * not specialised. */
static void fallback_normals(Coords c, Ids faces, const int32_t *weld_of, int64_t face_count,
                             double degenerate_length, double *sum, const unsigned char *state)
{
    const double origin[3] = {0, 0, 0};
    for (int k = 0; k < 3; k++)
        for (int64_t f = 0; f < face_count; f++) {
            int32_t w = weld_of[id_at(faces, 3 * f + k)];
            if (state[w] != 2)
                continue;
            double n[3], *s = sum + 3 * (int64_t)w;
            face_normal(c, faces, f, origin, n);
            double length = length3(n);
            if (length > degenerate_length) {
                s[0] = n[0] / length;
                s[1] = n[1] / length;
                s[2] = n[2] / length;
            } else {
                s[0] = s[1] = 0.0;
                s[2] = 1.0;
            }
        }
}

/* vertex_normals(positions, wide, faces, faces_wide, weld int32, out (V, 3) of positions' type,
 *                degenerate_length, progress) -> (degenerate faces, degenerate normals)
 * Area-weighted: the sum of the face normals at each welded vertex in face order, normalised;
 * a sum no longer than degenerate_length takes the unit normal of the last face at that
 * vertex (every face's corner 0, then corner 1, then corner 2), or +z; unused vertices +z.
 * progress(fraction) is called after every PROGRESS_FACES faces (with the GIL). */
#define PROGRESS_FACES (1 << 16) /* a few milliseconds of work between reports */

PyObject *mk_vertex_normals(PyObject *self, PyObject *args)
{
    Py_buffer pos, tri, wb, out;
    int wide, faces_wide;
    double degenerate_length;
    PyObject *progress;
    if (!PyArg_ParseTuple(args, "y*iy*iy*w*dO", &pos, &wide, &tri, &faces_wide, &wb, &out, &degenerate_length,
                          &progress))
        return NULL;
    Coords c = {pos.buf, wide};
    Ids faces = {tri.buf, faces_wide};
    const int32_t *weld_of = wb.buf;
    int64_t count = rows_of(&pos, wide), face_count = rows_of(&tri, faces_wide);
    double *sum = calloc(3 * (size_t)(count ? count : 1), sizeof(double));
    unsigned char *state = calloc((size_t)(count ? count : 1), 1); /* 1 used, 2 used and vanished */
    PyObject *result = NULL;
    if (sum == NULL || state == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    int64_t degenerate_faces = 0, degenerate_normals = 0, vanished = 0;
    Bad bad = {-1, mk_first_outside_weld(weld_of, count)};
    if (bad.weld >= 0) {
        mk_raise_bad(bad, count);
        goto done;
    }
    for (int64_t first = 0; first < face_count; first += PROGRESS_FACES) {
        int64_t last = first + PROGRESS_FACES < face_count ? first + PROGRESS_FACES : face_count;
        Py_BEGIN_ALLOW_THREADS
        DISPATCH(accumulate_normals, c, faces, weld_of, count, first, last, degenerate_length, sum, state,
                 &degenerate_faces, &bad);
        Py_END_ALLOW_THREADS
        if (bad.triangle >= 0) {
            mk_raise_bad(bad, count);
            goto done;
        }
        if (progress != Py_None) {
            PyObject *r = PyObject_CallFunction(progress, "d", (double)last / (double)face_count);
            if (r == NULL)
                goto done;
            Py_DECREF(r);
        }
    }
    Py_BEGIN_ALLOW_THREADS
    for (int64_t v = 0; v < count; v++) {
        if (weld_of[v] != v)
            continue;
        double *s = sum + 3 * v;
        double length = length3(s);
        if (length > degenerate_length) {
            s[0] /= length;
            s[1] /= length;
            s[2] /= length;
        } else {
            s[0] = s[1] = 0.0;
            s[2] = 1.0;
            if (state[v]) {
                state[v] = 2;
                degenerate_normals++;
                vanished++;
            }
        }
    }
    if (vanished)
        fallback_normals(c, faces, weld_of, face_count, degenerate_length, sum, state);
    for (int64_t v = 0; v < count; v++) {
        const double *s = sum + 3 * (int64_t)weld_of[v];
        if (wide) {
            double *o = (double *)out.buf + 3 * v;
            o[0] = s[0], o[1] = s[1], o[2] = s[2];
        } else {
            float *o = (float *)out.buf + 3 * v;
            o[0] = (float)s[0], o[1] = (float)s[1], o[2] = (float)s[2];
        }
    }
    Py_END_ALLOW_THREADS
    result = Py_BuildValue("LL", (long long)degenerate_faces, (long long)degenerate_normals);
done:
    free(sum);
    free(state);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&tri);
    PyBuffer_Release(&wb);
    PyBuffer_Release(&out);
    return result;
}

/* interleave(positions, wide, normals, order or None, order_wide, centre (x, y, z), start, stop, out)
 * Rows start..stop of the vertex buffer: out[r] = (float32(p[v] - centre), float32(n[v])) with
 * v = order[start + r] (or start + r), the difference taken in double. */
PyObject *mk_interleave(PyObject *self, PyObject *args)
{
    Py_buffer pos, nrm, out, ord = {0};
    int wide, order_wide;
    PyObject *order;
    double centre[3];
    Py_ssize_t start, stop;
    if (!PyArg_ParseTuple(args, "y*iy*Oi(ddd)nnw*", &pos, &wide, &nrm, &order, &order_wide, &centre[0], &centre[1],
                          &centre[2], &start, &stop, &out))
        return NULL;
    PyObject *result = NULL;
    if (order != Py_None && PyObject_GetBuffer(order, &ord, PyBUF_SIMPLE) < 0)
        goto done;
    Coords c = {pos.buf, wide}, n = {nrm.buf, wide};
    Ids pick = {ord.buf, order_wide};
    int64_t count = rows_of(&pos, wide), bad = -1;
    float *rows = out.buf;
    Py_BEGIN_ALLOW_THREADS
    for (int64_t r = start; r < stop; r++) {
        int64_t v = order == Py_None ? r : id_at(pick, r);
        if (outside(v, count)) {
            bad = r;
            break;
        }
        float *row = rows + 6 * (r - start);
        for (int k = 0; k < 3; k++) {
            row[k] = (float)(coord(c, 3 * v + k) - centre[k]);
            row[3 + k] = (float)coord(n, 3 * v + k);
        }
    }
    Py_END_ALLOW_THREADS
    if (bad >= 0)
        PyErr_Format(PyExc_ValueError, "vertex order must lie in [0, %lld): row %lld is outside", (long long)count,
                     (long long)bad);
    else {
        Py_INCREF(Py_None);
        result = Py_None;
    }
done:
    if (ord.obj != NULL)
        PyBuffer_Release(&ord);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&nrm);
    PyBuffer_Release(&out);
    return result;
}
