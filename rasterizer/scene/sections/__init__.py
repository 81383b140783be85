"""One module per section of a scene file, each with its keys, defaults, ranges and checks.

Each module's `check_*` functions take the run's `checks.Validator` and the
raw value (below the top level also its key path) and return the checked
schema objects; `scene.validate` assembles them into a `Scene`.
"""
