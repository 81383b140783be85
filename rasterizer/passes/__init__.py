"""The render passes: each step of a render as a function or pass object over
one `Frame` record (`passes.frame`).

`prepare` holds the steps every render runs (pack, front end, plan, kernel
loading, the supersampling filter); `zbuffer_pass`, `scanline_pass`,
`abuffer_pass` and `raycast_pass` are the visibility passes, one module each (`passes.base` says
what a pass is), found by name in `passes.registry`.
"""
