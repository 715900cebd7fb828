/* The module viewer.mesh._mesh_kernels: its method table, and the id checks every file uses. */
#include "kernels.h"

PyObject *mk_raise_bad(Bad bad, int64_t count)
{
    if (bad.triangle >= 0)
        PyErr_Format(PyExc_ValueError, "triangle ids must lie in [0, %lld): face %lld has one outside",
                     (long long)count, (long long)(bad.triangle / 3));
    else
        PyErr_Format(PyExc_ValueError, "weld ids must lie in [0, %lld): vertex %lld's is outside",
                     (long long)count, (long long)bad.weld);
    return NULL;
}

int64_t mk_first_outside_weld(const int32_t *weld_of, int64_t count)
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

static PyMethodDef methods[] = {
    {"bounds", mk_bounds, METH_VARARGS, "((min x, y, z), (max x, y, z)) of (V, 3) coordinates."},
    {"weld", mk_weld, METH_VARARGS, "The smallest index at each vertex's position."},
    {"vertex_normals", mk_vertex_normals, METH_VARARGS, "Area-weighted vertex normals over welded vertices."},
    {"encloses_volume", mk_encloses_volume, METH_VARARGS, "Closed, consistently oriented, positive volume."},
    {"interleave", mk_interleave, METH_VARARGS, "Vertex buffer rows: position - centre, normal, float32."},
    {"coherent_order", mk_coherent_order, METH_VARARGS, "Faces along a Morton curve, vertices by first use."},
    {"obj_counts", mk_obj_counts, METH_VARARGS, "(vertices, triangles) of an OBJ text."},
    {"obj_fill", mk_obj_fill, METH_VARARGS, "An OBJ text's positions and fanned triangles; 0 or a bad line."},
    {"covering_triangles", mk_covering_triangles, METH_VARARGS, "The triangles of a frame that can cover a sample."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_mesh_kernels",
                                    "The O(n) passes over a big mesh (viewer/mesh/analysis.py wraps them).", -1,
                                    methods, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__mesh_kernels(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m && (PyModule_AddIntConstant(m, "COVERING_WORK_BYTES", mk_covering_work_bytes()) < 0
              || PyModule_AddIntConstant(m, "COVERING_MAX_FRAME", mk_covering_max_frame()) < 0)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
