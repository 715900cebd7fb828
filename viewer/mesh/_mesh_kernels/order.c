#include "kernels.h"

/* --- the coherent triangle order -------------------------------------------------------------
 * coherent_order(positions, wide, faces, faces_wide, face_order int64 (F), vertex_order int64 (V),
 *                renumbered int32 (F, 3)) -> vertices used
 * Faces sorted (stably) by the 30-bit Morton code of their centroid p0 + p1 + p2 (float32, as
 * float32 sums of the positions' values) in a 1024^3 grid over the centroids' box, cell =
 * clamp(int((c - lo) * float32(1023 / max(hi - lo, 1e-30))), 0, 1023) per axis; vertices
 * renumbered in order of first use in that order. */

static ALWAYS_INLINE uint32_t spread_bits(uint32_t x)
{
    x &= 0x3FF;
    x = (x | (x << 16)) & 0x30000FF;
    x = (x | (x << 8)) & 0x300F00F;
    x = (x | (x << 4)) & 0x30C30C3;
    return (x | (x << 2)) & 0x9249249;
}

static ALWAYS_INLINE float centroid_axis(Coords c, int64_t i0, int64_t i1, int64_t i2, int k)
{
    if (c.wide) { /* the float64 sums rounded to float32 after each add */
        /* volatile: GCC 12's vectorizer otherwise drops this rounding for x and y (addpd, addpd,
         * cvtpd2ps), and the order would depend on the compiler */
        volatile float pair = (float)(coord(c, 3 * i0 + k) + coord(c, 3 * i1 + k));
        return (float)((double)pair + coord(c, 3 * i2 + k));
    }
    const float *p = c.data;
    float sum = p[3 * i0 + k] + p[3 * i1 + k];
    return sum + p[3 * i2 + k];
}

static ALWAYS_INLINE void centroids_of(Coords c, Ids faces, int64_t count, int64_t face_count, float *centroid,
                                       Bad *bad)
{
    for (int64_t f = 0; f < face_count; f++) {
        int64_t i0 = id_at(faces, 3 * f), i1 = id_at(faces, 3 * f + 1), i2 = id_at(faces, 3 * f + 2);
        if (outside(i0, count) || outside(i1, count) || outside(i2, count)) {
            bad->triangle = 3 * f;
            return;
        }
        for (int k = 0; k < 3; k++)
            centroid[3 * f + k] = centroid_axis(c, i0, i1, i2, k);
    }
}

PyObject *mk_coherent_order(PyObject *self, PyObject *args)
{
    Py_buffer pos, tri, face_out, vertex_out, renumbered;
    int wide, faces_wide;
    if (!PyArg_ParseTuple(args, "y*iy*iw*w*w*", &pos, &wide, &tri, &faces_wide, &face_out, &vertex_out,
                          &renumbered))
        return NULL;
    Coords c = {pos.buf, wide};
    Ids faces = {tri.buf, faces_wide};
    int64_t count = rows_of(&pos, wide), face_count = rows_of(&tri, faces_wide), used = 0;
    size_t n = (size_t)(face_count ? face_count : 1);
    float *centroid = malloc(3 * n * sizeof(float));
    uint32_t *key = malloc(n * sizeof(uint32_t)), *key2 = malloc(n * sizeof(uint32_t));
    uint32_t *order = malloc(n * sizeof(uint32_t)), *order2 = malloc(n * sizeof(uint32_t));
    int32_t *new_id = malloc((size_t)(count ? count : 1) * sizeof(int32_t));
    PyObject *result = NULL;
    if (!centroid || !key || !key2 || !order || !order2 || !new_id) {
        PyErr_NoMemory();
        goto done;
    }
    Bad bad = {-1, -1};
    Py_BEGIN_ALLOW_THREADS
    DISPATCH(centroids_of, c, faces, count, face_count, centroid, &bad);
    if (bad.triangle >= 0)
        goto checked;
    float lo[3], hi[3], scale[3];
    for (int k = 0; k < 3; k++)
        lo[k] = hi[k] = face_count ? centroid[k] : 0.0f;
    for (int64_t f = 1; f < face_count; f++)
        for (int k = 0; k < 3; k++) {
            float x = centroid[3 * f + k];
            lo[k] = x < lo[k] ? x : lo[k];
            hi[k] = x > hi[k] ? x : hi[k];
        }
    for (int k = 0; k < 3; k++) {
        float extent = hi[k] - lo[k];
        scale[k] = 1023.0f / (extent > 1e-30f ? extent : 1e-30f);
    }
    for (int64_t f = 0; f < face_count; f++) {
        uint32_t code = 0;
        for (int k = 0; k < 3; k++) {
            float cell = (centroid[3 * f + k] - lo[k]) * scale[k];
            int64_t whole = (int64_t)cell; /* toward zero, as NumPy's astype */
            whole = whole < 0 ? 0 : (whole > 1023 ? 1023 : whole);
            code |= spread_bits((uint32_t)whole) << k;
        }
        key[f] = code;
        order[f] = (uint32_t)f;
    }
    /* stable LSD radix sort of (code, face) by code, 8 bits a pass (30-bit codes: 4 passes) */
    for (int shift = 0; shift < 32; shift += 8) {
        int64_t histogram[257] = {0};
        for (int64_t f = 0; f < face_count; f++)
            histogram[((key[f] >> shift) & 0xFF) + 1]++;
        for (int b = 0; b < 256; b++)
            histogram[b + 1] += histogram[b];
        for (int64_t f = 0; f < face_count; f++) {
            int64_t at = histogram[(key[f] >> shift) & 0xFF]++;
            key2[at] = key[f];
            order2[at] = order[f];
        }
        uint32_t *swap = key; key = key2; key2 = swap;
        swap = order; order = order2; order2 = swap;
    }
    int64_t *face_order = face_out.buf, *vertex_order = vertex_out.buf;
    int32_t *out = renumbered.buf;
    for (int64_t v = 0; v < count; v++)
        new_id[v] = -1;
    for (int64_t r = 0; r < face_count; r++) {
        int64_t f = order[r];
        face_order[r] = f;
        for (int k = 0; k < 3; k++) {
            int64_t v = id_at(faces, 3 * f + k);
            if (new_id[v] < 0) {
                new_id[v] = (int32_t)used;
                vertex_order[used++] = v;
            }
            out[3 * r + k] = new_id[v];
        }
    }
checked:
    Py_END_ALLOW_THREADS
    if (bad.triangle >= 0)
        mk_raise_bad(bad, count);
    else
        result = PyLong_FromLongLong((long long)used);
done:
    free(centroid);
    free(key);
    free(key2);
    free(order);
    free(order2);
    free(new_id);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&tri);
    PyBuffer_Release(&face_out);
    PyBuffer_Release(&vertex_out);
    PyBuffer_Release(&renumbered);
    return result;
}
