"""Triangle meshes: the Mesh and its built-ins and files (meshes), GL-free analysis (welding,
normals, the closed-mesh test, vertex rows, a cache-friendly order), the simplified stand-ins drawn
while the camera moves (standins), and the compiled passes (_mesh_kernels/, C)."""
