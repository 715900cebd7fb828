"""The speed studies (docs/speed.md): throughput against the Python peers, Python's overhead, a
frame's breakdown, start-up, ablation, scaling, and big meshes; their shared workload."""
