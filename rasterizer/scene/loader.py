"""Reading scene files: TOML text to a dict, and a dict to a validated Scene.

A missing file raises FileNotFoundError unchanged (the CLI maps it to its own
exit status); everything else that is wrong with the file, from unreadable
bytes to TOML syntax, is a SceneError naming the file and, for syntax, the
line and column.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from rasterizer.scene.errors import SceneError
from rasterizer.scene.schema import Scene
from rasterizer.scene.validate import scene_from_dict

__all__ = ["read_scene_dict", "load_scene"]

# Python 3.11-3.13 put the position only in the message text.
_POSITION = re.compile(r"^(?P<msg>.*?)\s*\(at line (?P<line>\d+), column (?P<col>\d+)\)$", re.S)
_AT_END = re.compile(r"^(?P<msg>.*?)\s*\(at end of document\)$", re.S)


def _end_position(text: str) -> tuple[int, int]:
    lines = text.split("\n")
    return len(lines), len(lines[-1]) + 1


def _syntax_error(path: Path, err: tomllib.TOMLDecodeError, text: str) -> SceneError:
    line = getattr(err, "lineno", None)
    col = getattr(err, "colno", None)
    msg = getattr(err, "msg", None)
    if line is None or col is None or msg is None:
        text_msg = str(err)
        m = _POSITION.match(text_msg)
        if m:
            msg, line, col = m["msg"], int(m["line"]), int(m["col"])
        else:
            m = _AT_END.match(text_msg)
            msg = m["msg"] if m else text_msg
            line, col = _end_position(text)
    return SceneError(f"{path}: line {line}, column {col}: {msg}")


def read_scene_dict(path: str | Path) -> dict:
    """The TOML file at `path` as a plain dict, not yet validated.

    An OBJ file (`.obj`) reads as a scene of its own: the model with a
    default camera and lights (`obj_scene.scene_dict_from_obj`).
    """
    path = Path(path)
    if path.suffix.lower() == ".obj":
        from rasterizer.scene.obj_scene import scene_dict_from_obj

        return scene_dict_from_obj(path)
    from rasterizer.scene.files import read_input

    data = read_input(path, "scene")  # a regular file under the size limit (the user named it: no tree check)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise SceneError(f"{path}: line {line}, column {col}: not UTF-8 text (TOML files are UTF-8)") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise _syntax_error(path, e, text) from None
    except RecursionError:  # tomllib parses nested arrays and tables recursively
        raise SceneError(f"{path}: arrays or inline tables nested too deeply to read "
                         "(no scene needs more than a few levels)") from None
    except ValueError as e:
        # Python refuses to convert integers of more than sys.get_int_max_str_digits()
        # digits (4300 by default): quadratic work otherwise.
        if "digits" not in str(e):
            raise
        raise SceneError(f"{path}: an integer with thousands of digits; no scene value needs more than a few") from None


def load_scene(path: str | Path, *, allow_outside: bool = False) -> Scene:
    """Read and validate a scene file (or an OBJ, see read_scene_dict); relative paths
    in it resolve against its directory, and the files it names must lie in
    that directory's tree unless `allow_outside` (`scene.files`)."""
    path = Path(path)
    d = read_scene_dict(path)
    return scene_from_dict(d, source=str(path), base_dir=path.parent, allow_outside=allow_outside)
