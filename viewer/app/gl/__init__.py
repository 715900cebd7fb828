"""The app's drawing: its own GL pieces (view target, present pass, lines, timer), the 3D view,
putting a frame on the window, the overlays' geometry, and warming shader variants."""
