/* The closed-mesh test. */
#include "kernels.h"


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
PyObject *mk_encloses_volume(PyObject *self, PyObject *args)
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
    Bad bad = {-1, mk_first_outside_weld(weld_of, count)};
    if (bad.weld >= 0) {
        mk_raise_bad(bad, count);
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
        mk_raise_bad(bad, count);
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
