#include "kernels.h"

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

PyObject *mk_obj_counts(PyObject *self, PyObject *args)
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

PyObject *mk_obj_fill(PyObject *self, PyObject *args)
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
