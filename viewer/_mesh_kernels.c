/* The O(n) passes over a big mesh, in C: its bounding box, the weld, the area-weighted vertex
 * normals and the closed-mesh test. viewer/mesh_analysis.py wraps each one (its docstrings
 * give the definitions); NumPy arrays arrive through the buffer protocol, C-contiguous, with
 * their element widths passed alongside (checked by the wrappers). The GIL is released while
 * a pass runs, so a loading or analysis thread leaves the window drawing.
 *
 * Vertex ids are below 2^31 (a mesh with more vertices would not fit in memory): ids are
 * int32 inside, and every work array is sized per vertex or per directed edge.
 * Arithmetic is double, in the order the docstrings state; compiled with -ffp-contract=off so
 * no fused multiply-add changes a rounding from one machine to the next. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define ALWAYS_INLINE inline __attribute__((always_inline))

/* Read-only views: float32 or float64 coordinates (V, 3), int32 or int64 ids. */
typedef struct { const void *data; int wide; } Coords;
typedef struct { const void *data; int wide; } Ids;

/* Rows of 3 elements, 8 bytes each if wide else 4, in a buffer. */
static int64_t rows_of(const Py_buffer *b, int wide)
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

static PyObject *raise_bad(Bad bad, int64_t count)
{
    if (bad.triangle >= 0)
        PyErr_Format(PyExc_ValueError, "triangle ids must lie in [0, %lld): face %lld has one outside",
                     (long long)count, (long long)(bad.triangle / 3));
    else
        PyErr_Format(PyExc_ValueError, "weld ids must lie in [0, %lld): vertex %lld's is outside",
                     (long long)count, (long long)bad.weld);
    return NULL;
}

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
static PyObject *bounds(PyObject *self, PyObject *args)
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

static PyObject *weld(PyObject *self, PyObject *args)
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
            __builtin_prefetch(table + slots[k], 1);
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

/* The first vertex whose weld entry is outside [0, count), or -1 (a pass over V int32s). */
static int64_t first_outside_weld(const int32_t *weld_of, int64_t count)
{
    int64_t bad = -1;
    Py_BEGIN_ALLOW_THREADS
    for (int64_t v = 0; v < count; v++)
        if (outside(weld_of[v], count)) {
            bad = v;
            break;
        }
    Py_END_ALLOW_THREADS
    return bad;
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

static PyObject *vertex_normals(PyObject *self, PyObject *args)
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
    Bad bad = {-1, first_outside_weld(weld_of, count)};
    if (bad.weld >= 0) {
        raise_bad(bad, count);
        goto done;
    }
    for (int64_t first = 0; first < face_count; first += PROGRESS_FACES) {
        int64_t last = first + PROGRESS_FACES < face_count ? first + PROGRESS_FACES : face_count;
        Py_BEGIN_ALLOW_THREADS
        DISPATCH(accumulate_normals, c, faces, weld_of, count, first, last, degenerate_length, sum, state,
                 &degenerate_faces, &bad);
        Py_END_ALLOW_THREADS
        if (bad.triangle >= 0) {
            raise_bad(bad, count);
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

/* --- the closed-mesh test ------------------------------------------------------------------ */

static int compare_entries(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

static void sort_entries(uint32_t *entries, int64_t n)
{
    if (n > 16) {
        qsort(entries, (size_t)n, sizeof(uint32_t), compare_entries);
        return;
    }
    for (int64_t i = 1; i < n; i++) { /* a vertex files about 6 entries */
        uint32_t x = entries[i];
        int64_t j = i;
        for (; j > 0 && entries[j - 1] > x; j--)
            entries[j] = entries[j - 1];
        entries[j] = x;
    }
}

static int32_t find_root(int32_t *parent, int32_t v)
{
    while (parent[v] != v) {
        parent[v] = parent[parent[v]]; /* path halving */
        v = parent[v];
    }
    return v;
}

static ALWAYS_INLINE void welded_face(Ids faces, const int32_t *weld_of, int64_t f, int32_t w[3])
{
    for (int k = 0; k < 3; k++)
        w[k] = weld_of[id_at(faces, 3 * f + k)];
}

/* Each welded directed edge (a, b) is filed under its lower end min(a, b) as the entry
 * 2 max(a, b) + (a < b): a closed, consistently oriented mesh files every edge twice, once each
 * way, so each vertex's sorted entries come in pairs (2o, 2o + 1) with no repeat. Entries fit
 * uint32 (ids < 2^31). First the entries per vertex are counted (start[v + 1]); *kept faces
 * survive the weld. */
static ALWAYS_INLINE void count_edges(Coords c, Ids faces, const int32_t *weld_of, int64_t count,
                                      int64_t face_count, const double origin[3], int64_t *start, int64_t *kept,
                                      double *volume, unsigned char *has_face, Bad *bad)
{
    int64_t survivors = 0;
    for (int64_t f = 0; f < face_count; f++) {
        int32_t w[3];
        for (int k = 0; k < 3; k++) {
            int64_t i = id_at(faces, 3 * f + k);
            if (outside(i, count)) {
                bad->triangle = 3 * f + k;
                return;
            }
            w[k] = weld_of[i];
        }
        if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0])
            continue;
        survivors++;
        for (int k = 0; k < 3; k++) {
            int32_t a = w[k], b = w[(k + 1) % 3];
            start[(a < b ? a : b) + 1]++;
        }
        /* The face's signed volume goes to its first welded vertex, and later to that vertex's
         * piece (encloses_volume): one pass over the faces fewer. */
        double n[3];
        face_normal(c, faces, f, origin, n);
        int64_t i0 = id_at(faces, 3 * f);
        double p0[3] = {coord(c, 3 * i0) - origin[0], coord(c, 3 * i0 + 1) - origin[1],
                        coord(c, 3 * i0 + 2) - origin[2]};
        volume[w[0]] += (p0[0] * n[0] + p0[1] * n[1] + p0[2] * n[2]) / 6.0;
        has_face[w[0]] = 1;
    }
    *kept = survivors;
}

static ALWAYS_INLINE void fill_edges(Coords c, Ids faces, const int32_t *weld_of, int64_t face_count,
                                     int64_t *fill, uint32_t *entry)
{
    for (int64_t f = 0; f < face_count; f++) {
        int32_t w[3];
        welded_face(faces, weld_of, f, w);
        if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0])
            continue;
        for (int k = 0; k < 3; k++) {
            int32_t a = w[k], b = w[(k + 1) % 3];
            entry[fill[a < b ? a : b]++] = 2u * (uint32_t)(a < b ? b : a) + (a < b);
        }
    }
}

/* encloses_volume(positions, wide, faces, faces_wide, weld int32, origin (x, y, z), min_volume)
 * -> bool. Faces are welded and those collapsing in the weld dropped; then (1) every directed
 * edge (a, b) occurs once and so does (b, a): each vertex's sorted entries (count_edges) are
 * pairs, one each way, without repeats; (2) union-find over those edges labels the connected
 * pieces and each piece's signed volume sum p0 . ((p1 - p0) x (p2 - p0)) / 6, p relative to
 * origin, exceeds min_volume. Fewer than 4 faces: False. */
static PyObject *encloses_volume(PyObject *self, PyObject *args)
{
    Py_buffer pos, tri, wb;
    int wide, faces_wide;
    double origin[3], min_volume;
    if (!PyArg_ParseTuple(args, "y*iy*iy*(ddd)d", &pos, &wide, &tri, &faces_wide, &wb, &origin[0], &origin[1],
                          &origin[2], &min_volume))
        return NULL;
    Coords c = {pos.buf, wide};
    Ids faces = {tri.buf, faces_wide};
    const int32_t *weld_of = wb.buf;
    int64_t count = rows_of(&pos, wide), face_count = rows_of(&tri, faces_wide);
    size_t vertices = (size_t)(count ? count : 1);
    int64_t *start = calloc(vertices + 1, sizeof(int64_t)); /* outgoing edges of v: start[v] .. start[v+1] */
    int32_t *parent = malloc(vertices * sizeof(int32_t));
    double *volume = calloc(vertices, sizeof(double));
    unsigned char *has_face = calloc(vertices, 1);
    uint32_t *entry = NULL;
    int64_t *fill = NULL;
    int closed = 1;
    PyObject *result = NULL;
    if (start == NULL || parent == NULL || volume == NULL || has_face == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    int64_t kept = 0;
    Bad bad = {-1, first_outside_weld(weld_of, count)};
    if (bad.weld >= 0) {
        raise_bad(bad, count);
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    DISPATCH(count_edges, c, faces, weld_of, count, face_count, origin, start, &kept, volume, has_face, &bad);
    if (bad.triangle >= 0)
        goto checked;
    for (int64_t v = 0; v < count; v++)
        start[v + 1] += start[v];
checked:
    Py_END_ALLOW_THREADS
    if (bad.triangle >= 0) {
        raise_bad(bad, count);
        goto done;
    }
    if (kept < 4) {
        closed = 0;
        goto answer;
    }
    entry = malloc((size_t)start[count] * sizeof(uint32_t));
    fill = malloc(vertices * sizeof(int64_t));
    if (entry == NULL || fill == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    memcpy(fill, start, (size_t)count * sizeof(int64_t));
    DISPATCH(fill_edges, c, faces, weld_of, face_count, fill, entry);
    for (int64_t v = 0; v < count; v++)
        parent[v] = (int32_t)v;
    for (int64_t v = 0; v < count && closed; v++) {
        uint32_t *pairs = entry + start[v];
        int64_t n = start[v + 1] - start[v];
        sort_entries(pairs, n);
        if (n % 2) {
            closed = 0;
            break;
        }
        for (int64_t i = 0; i < n; i += 2) {
            /* (2o, 2o + 1): the edge to o once each way; anything else is a hole, a flip or a repeat */
            if ((pairs[i] & 1u) || pairs[i + 1] != pairs[i] + 1 || (i + 2 < n && pairs[i + 2] <= pairs[i + 1])) {
                closed = 0;
                break;
            }
            int32_t a = find_root(parent, (int32_t)v), b = find_root(parent, (int32_t)(pairs[i] >> 1));
            if (a != b) /* the larger root hangs under the smaller */
                parent[a > b ? a : b] = a < b ? a : b;
        }
    }
    if (closed) {
        /* Parents are never above their vertex: in one ascending pass each vertex finds its root
         * flattened already, and hands its faces' volume to it. */
        for (int64_t v = 0; v < count; v++) {
            int32_t root = parent[v] = parent[parent[v]];
            if (root != v && has_face[v]) {
                volume[root] += volume[v];
                has_face[root] = 1;
            }
        }
        for (int64_t v = 0; v < count; v++)
            if (parent[v] == v && has_face[v] && !(volume[v] > min_volume))
                closed = 0;
    }
    Py_END_ALLOW_THREADS
answer:
    result = PyBool_FromLong(closed);
done:
    free(start);
    free(parent);
    free(volume);
    free(has_face);
    free(entry);
    free(fill);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&tri);
    PyBuffer_Release(&wb);
    return result;
}

/* interleave(positions, wide, normals, order or None, order_wide, centre (x, y, z), start, stop, out)
 * Rows start..stop of the vertex buffer: out[r] = (float32(p[v] - centre), float32(n[v])) with
 * v = order[start + r] (or start + r), the difference taken in double. */
static PyObject *interleave(PyObject *self, PyObject *args)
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

/* --- OBJ geometry ---------------------------------------------------------------------------
 * obj_counts(text) -> (vertices, triangles); obj_fill(text, positions float64 (V, 3),
 * faces int64 (T, 3)) -> 0, or the number of the first line it cannot read.
 * Only `v x y z` (further numbers ignored) and `f a b c ...` (polygons as fans from their
 * first corner; `a/t/n` takes a; negative ids count back from the last vertex so far) are
 * read; every other statement (vt, vn, usemtl, o, g, s, comments) is skipped: the geometry
 * a `mesh = "x.obj"` object draws. Ids are 0-based on output; 0 in the file is an error.
 * The text must end with a newline (the wrapper sees to it): strtod and strtoll then stop
 * inside the buffer. */

static const char *line_end(const char *p, const char *end)
{
    const char *nl = memchr(p, '\n', (size_t)(end - p));
    return nl ? nl : end;
}

static int blank(char ch)
{
    return ch == ' ' || ch == '\t' || ch == '\r';
}

static int statement(const char *p, const char *eol, char kind)
{
    return eol - p >= 2 && p[0] == kind && blank(p[1]);
}

static PyObject *obj_counts(PyObject *self, PyObject *args)
{
    Py_buffer text;
    if (!PyArg_ParseTuple(args, "y*", &text))
        return NULL;
    const char *p = text.buf, *end = p + text.len;
    long long vertices = 0, triangles = 0;
    Py_BEGIN_ALLOW_THREADS
    while (p < end) {
        const char *eol = line_end(p, end);
        if (statement(p, eol, 'v'))
            vertices++;
        else if (statement(p, eol, 'f')) {
            long long corners = 0;
            for (const char *q = p + 1; q < eol;) {
                while (q < eol && blank(*q))
                    q++;
                if (q < eol)
                    corners++;
                while (q < eol && !blank(*q))
                    q++;
            }
            triangles += corners > 2 ? corners - 2 : 0;
        }
        p = eol + 1;
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&text);
    return Py_BuildValue("LL", vertices, triangles);
}

static PyObject *obj_fill(PyObject *self, PyObject *args)
{
    Py_buffer text, pos, tri;
    if (!PyArg_ParseTuple(args, "y*w*w*", &text, &pos, &tri))
        return NULL;
    const char *p = text.buf, *end = p + text.len;
    double *positions = pos.buf;
    int64_t *faces = tri.buf;
    int64_t vertex_room = pos.len / 24, triangle_room = tri.len / 24;
    int64_t vertices = 0, triangles = 0, line = 0, bad = 0;
    Py_BEGIN_ALLOW_THREADS
    while (p < end && !bad) {
        const char *eol = line_end(p, end), *here = p;
        line++;
        if (statement(here, eol, 'v')) {
            if (vertices >= vertex_room) {
                bad = line;
                break;
            }
            char *next = (char *)here + 1;
            for (int k = 0; k < 3; k++) {
                char *after;
                double x = strtod(next, &after);
                if (after == next || after > eol) {
                    bad = line;
                    break;
                }
                positions[3 * vertices + k] = x;
                next = after;
            }
            vertices++;
        } else if (statement(here, eol, 'f')) {
            int64_t first = -1, previous = -1;
            char *next = (char *)here + 1;
            for (;;) {
                while (next < eol && blank(*next))
                    next++;
                if (next >= eol)
                    break;
                char *after;
                long long id = strtoll(next, &after, 10);
                if (after == next || id == 0) {
                    bad = line;
                    break;
                }
                id = id > 0 ? id - 1 : vertices + id; /* negative: back from the last vertex so far */
                while (after < eol && !blank(*after)) /* /t/n of this corner */
                    after++;
                next = after;
                if (first < 0)
                    first = id;
                else if (previous < 0)
                    previous = id;
                else {
                    if (triangles >= triangle_room) {
                        bad = line;
                        break;
                    }
                    faces[3 * triangles] = first;
                    faces[3 * triangles + 1] = previous;
                    faces[3 * triangles + 2] = id;
                    triangles++;
                    previous = id;
                }
            }
        }
        p = eol + 1;
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&text);
    PyBuffer_Release(&pos);
    PyBuffer_Release(&tri);
    return PyLong_FromLongLong(bad);
}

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
    if (c.wide) /* the float64 sums rounded to float32 after each add */
        return (float)((double)(float)(coord(c, 3 * i0 + k) + coord(c, 3 * i1 + k)) + coord(c, 3 * i2 + k));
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

static PyObject *coherent_order(PyObject *self, PyObject *args)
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
        raise_bad(bad, count);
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

static PyMethodDef methods[] = {
    {"bounds", bounds, METH_VARARGS, "((min x, y, z), (max x, y, z)) of (V, 3) coordinates."},
    {"weld", weld, METH_VARARGS, "The smallest index at each vertex's position."},
    {"vertex_normals", vertex_normals, METH_VARARGS, "Area-weighted vertex normals over welded vertices."},
    {"encloses_volume", encloses_volume, METH_VARARGS, "Closed, consistently oriented, positive volume."},
    {"interleave", interleave, METH_VARARGS, "Vertex buffer rows: position - centre, normal, float32."},
    {"coherent_order", coherent_order, METH_VARARGS, "Faces along a Morton curve, vertices by first use."},
    {"obj_counts", obj_counts, METH_VARARGS, "(vertices, triangles) of an OBJ text."},
    {"obj_fill", obj_fill, METH_VARARGS, "An OBJ text's positions and fanned triangles; 0 or a bad line."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_mesh_kernels",
                                    "The O(n) passes over a big mesh (viewer/mesh_analysis.py wraps them).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__mesh_kernels(void)
{
    return PyModule_Create(&module);
}
