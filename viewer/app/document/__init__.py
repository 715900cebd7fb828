"""The scene as a document: editing it (save, undo, revert), loading it in the background and at
start-up, screenshots of it, and the shader and scene files watched and reloaded."""
