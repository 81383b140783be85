"""The front end: a camera and a viewport in, clipped and snapped screen triangles out."""
