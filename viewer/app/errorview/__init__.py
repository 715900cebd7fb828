"""The "error vs reference" view: the NumPy reference of the current view drawn in the background
and compared with the GPU frame (comparison), when to start it (controller), its colour bar (legend)."""
