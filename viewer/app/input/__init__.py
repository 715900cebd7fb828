"""What the user does: the input dispatch the window forwards to, the key table, mouse drags,
light drags in the view and picking a surface point. GL-free."""
