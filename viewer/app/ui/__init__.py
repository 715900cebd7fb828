"""What the user sees of the app besides the 3D view: the imgui panel and its sections, the status
bar and its view-model, the overlay labels and help, the window's layout. UI only."""
