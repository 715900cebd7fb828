"""Files in and out: the direct mesh readers (PLY, STL, OBJ geometry), OBJ/MTL as written, the
materials of mesh files, texture maps, images written (PNG, EXR, .npy, animations) and scenes saved."""
