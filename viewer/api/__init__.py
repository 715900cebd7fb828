"""The Python API's own modules (``import viewer`` re-exports what users call):

build.py      Scene.add_mesh / add_light / frame: scenes built in code with the loader's readers
one_shot.py   viewer.render: one frame with the command line's options
windows.py    viewer.show and ShowHandle: the window, blocking or driven from a script
snapshot.py   the viewer_snapshot pytest plugin (entry point pytest11); its comparison in
              snapshot_compare.py, its files (baselines, pictures, page) in snapshot_files.py
"""
