"""Figures made of many frames: sweeps (a grid of cells, one per combination of values) and
turntables (the camera once around the target, as GIF, WebP, APNG or MP4)."""
