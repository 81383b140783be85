"""The `rasterizer` command: `render` a scene file to an image, or `check` it.

Start-up cost matters for a command line tool, and `--help` or `check` must
never pay for compiling kernels: this module imports only the standard
library at import time. The scene package (NumPy) is imported by the
commands, and the render pipeline (Numba) only inside `render`.

Exit codes follow BSD sysexits so scripts can tell failures apart:
0 ok, 2 usage (argparse), 65 invalid scene or override (EX_DATAERR),
66 missing input (EX_NOINPUT), 69 a needed optional package is missing
(EX_UNAVAILABLE), 73 cannot write output (EX_CANTCREAT), and for a signal
128 + its number, as shells report a death by it: 130 SIGINT (Ctrl-C), 143
SIGTERM, 129 SIGHUP (`rasterizer.interrupts`). `sweep` exits 1 when some of
its jobs failed (each is reported; the others are written).

Interruptions lose nothing: `render` checks that every output can be
written before it starts, renders in a worker thread (the kernels release
the GIL) so the main thread answers a signal at once, even inside a long
kernel, and commits the image, its AOVs and the stats sidecar together
(`image.write.commit_together`): a signal leaves the previous files as they
were and no temporary file behind.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from rasterizer.overrides import OverrideError, apply_override, parse_key_path, parse_value  # noqa: F401
from rasterizer.quoting import excerpt

EX_OK = 0
EX_USAGE = 2
EX_DATAERR = 65
EX_NOINPUT = 66
EX_UNAVAILABLE = 69
EX_JOBS_FAILED = 1
EX_CANTCREAT = 73
EX_INTERRUPTED = 130

PROG = "rasterizer"


# --------------------------------------------------------------------------
# -D key.path=value overrides (rasterizer.overrides: standard library only)


def _override_arg(text: str) -> tuple[str, str]:
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"expected key.path=value, got {excerpt(text)}")
    return key.strip(), value.strip()


def _size_arg(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if m is None or int(m.group(1)) < 1 or int(m.group(2)) < 1:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT with positive integers, e.g. 320x240, got {excerpt(text)}")
    return int(m.group(1)), int(m.group(2))


def _pixel_arg(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*,\s*(\d+)\s*", text)
    if m is None:
        raise argparse.ArgumentTypeError(f"expected X,Y pixel coordinates (column, row from the top-left pixel, "
                                         f"from 0), e.g. 120,80, got {excerpt(text)}")
    return int(m.group(1)), int(m.group(2))


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {excerpt(text)}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {n}")
    return n


# --------------------------------------------------------------------------
# argument parsing

# Kept literal (not imported from the schema) so --help loads nothing but the
# standard library; tests check they match rasterizer.scene.schema.
SHADING_CHOICES = ("flat", "gouraud", "phong")
VISIBILITY_CHOICES = ("auto", "scanline", "zbuffer", "abuffer", "raycast")
BACKEND_CHOICES = ("numba", "numpy")
PRECISION_CHOICES = ("float64", "float32")  # schema.SHADING_PRECISIONS
TONE_CHOICES = ("none", "reinhard")  # schema.TONES
AOV_CHOICES = ("depth", "normal", "face")  # shading.aov.AOV_NAMES
TERM_CHOICES = ("emission", "ambient", "diffuse", "specular", "fog", "background")  # shading.aov.TERM_NAMES
LIGHT_TERM_CHOICES = ("ambient", "diffuse", "specular")  # shading.aov.LIGHT_TERM_NAMES, as "diffuse@0"
_LIGHT_TERM = re.compile(r"(ambient|diffuse|specular)@(0|[1-9][0-9]{0,5})")


def _aov_list(text: str) -> tuple[str, ...]:
    """`--aov depth,normal` -> ("depth", "normal"); unknown names are usage errors."""
    import difflib

    names: list[str] = []
    for raw in text.split(","):
        name = raw.strip()
        if not name:
            continue
        if name not in AOV_CHOICES + TERM_CHOICES and not _LIGHT_TERM.fullmatch(name):
            # Suggest only for words a person types (a huge one would make difflib crawl).
            close = (difflib.get_close_matches(name.lower(), AOV_CHOICES + TERM_CHOICES, n=1)
                     if len(name) <= 64 else [])
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise argparse.ArgumentTypeError(
                f"unknown AOV {excerpt(name)}{hint}; expected a comma-separated list of "
                f"{', '.join(AOV_CHOICES + TERM_CHOICES)}, or {'/'.join(LIGHT_TERM_CHOICES)}@N for light N"
            )
        if name not in names:
            names.append(name)
    if not names:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of {', '.join(AOV_CHOICES)}, got {excerpt(text)}")
    return tuple(names)


def _frames_arg(text: str):
    m = re.fullmatch(r"\s*(\d+)\s*(?:\.\.\s*(\d+)\s*)?", text)
    if text.strip() == "scene":
        return "scene"
    if m is None or (m.group(2) is not None and int(m.group(2)) < int(m.group(1))):
        raise argparse.ArgumentTypeError(f"expected FIRST..LAST (e.g. 1..120), one frame number, or 'scene'; got {excerpt(text)}")
    first = int(m.group(1))
    return first, int(m.group(2)) if m.group(2) is not None else first


def _finite_float(text: str) -> float:
    import math

    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {excerpt(text)}") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {excerpt(text)}")
    return x


def _budget_arg(text: str):
    from rasterizer.memory import parse_size

    try:
        return parse_size(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    from rasterizer import __version__

    parser = argparse.ArgumentParser(
        prog=PROG,
        description="A software rasterizer: render TOML scene files to images.",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    overrides = argparse.ArgumentParser(add_help=False)
    overrides.add_argument(
        "-D",
        dest="overrides",
        metavar="KEY.PATH=VALUE",
        action="append",
        default=[],
        type=_override_arg,
        help="override a scene value; VALUE is TOML (else a plain string), "
        "e.g. -D render.width=320 -D camera.position=[0,1,5] -D lights[0].color=[1,0,0]",
    )
    overrides.add_argument(
        "--allow-outside",
        action="store_true",
        help="let the scene read mesh and material files outside its own directory tree",
    )

    strict = argparse.ArgumentParser(add_help=False)
    strict.add_argument(
        "--strict",
        action="store_true",
        help="read OBJ and MTL files strictly: a line the reader cannot use is an error, not a skipped line "
        "with a warning (sets strict = true on every file object)",
    )

    budget = argparse.ArgumentParser(add_help=False)
    budget.add_argument(
        "--max-memory",
        metavar="SIZE",
        type=_budget_arg,
        help="memory budget of the render, e.g. 4G, 512M or 50%% (of the memory available now), or 'unlimited' "
        "(default: 80%% of the available memory); a scene estimated over it fails before rendering (exit 65)",
    )

    r = sub.add_parser(
        "render",
        parents=[overrides, budget, strict],
        help="render a scene to an image",
        description="Render SCENE to an image (.png; .npy or .pfm for float32 linear radiance).",
    )
    r.add_argument("scene", metavar="SCENE", type=Path, help="scene file (TOML), or an OBJ file to render on its own")
    r.add_argument("-o", "--output", metavar="OUT", type=Path, help="output file (default: SCENE's name with .png, here)")
    r.add_argument("--size", metavar="WxH", type=_size_arg, help="image size, e.g. 320x240")
    r.add_argument("--shading", choices=SHADING_CHOICES)
    r.add_argument("--visibility", choices=VISIBILITY_CHOICES)
    r.add_argument("--backend", choices=BACKEND_CHOICES)
    r.add_argument("--shading-precision", choices=PRECISION_CHOICES,
                   help="float type of the lighting arithmetic (geometry and depth stay float64)")
    r.add_argument("--samples", metavar="N", type=_positive_int, help="supersampling per axis")
    r.add_argument(
        "--aov",
        metavar="LIST",
        type=_aov_list,
        help=f"also write AOVs beside OUT, comma-separated from {','.join(AOV_CHOICES)} "
        "(OUT.depth.png, ...; .npy/.pfm raw values when OUT is .npy/.pfm) and the lighting terms "
        f"{','.join(TERM_CHOICES)}, per light {'/'.join(LIGHT_TERM_CHOICES)}@N (N: the light's index "
        "from 0), which sum to the linear image: float32 linear RGB in OUT.diffuse.pfm "
        "(OUT.diffuse.npy when OUT is .npy)",
    )
    r.add_argument("--exposure", metavar="STOPS", type=_finite_float, help="scale radiance by 2**STOPS before the tone curve")
    r.add_argument("--tone", choices=TONE_CHOICES, help="tone curve (reinhard: x / (1 + x))")
    r.add_argument("--explain", action="store_true", help="print the render plan (what runs, what is skipped and why)")
    r.add_argument("--explain-pixel", metavar="X,Y", type=_pixel_arg,
                   help="also print how pixel X,Y (column, row from the top-left pixel) got its colour: its "
                   "triangle, edge functions, depth, fragments and lighting terms (the image is written as usual)")
    r.add_argument("--no-prune", action="store_true", help="run every lighting term and light (for comparison)")
    r.add_argument("--first-run", choices=("numpy", "compile"), default="numpy",
                   help="when a kernel this render needs is not compiled yet: render with the NumPy path (the same "
                   "PNG bytes, in seconds) and compile in the background for later runs (numpy, the default, for "
                   "PNG outputs), or compile now and wait (compile; also what --backend numba and raw float "
                   "outputs, .npy, .pfm and lighting-term AOVs, do)")
    r.add_argument("--reference", metavar="REF", type=Path,
                   help="compare with a reference image (.png, .npy, .pfm): print RMSE and PSNR")
    r.add_argument("--metadata", metavar="WHAT", choices=("timings",),
                   help="also write the stage timings into the PNG (then its bytes differ from run to run)")
    r.add_argument("--stats", metavar="JSON", type=Path, help="write the render's stats (timings, counts) to this file")
    r.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    r.set_defaults(func=cmd_render)

    pl = sub.add_parser(
        "plan",
        parents=[overrides, budget, strict],
        help="show the render plan without rendering",
        description="Print what rendering SCENE would run and what it would skip, and why.",
    )
    pl.add_argument("scene", metavar="SCENE", type=Path, help="scene file (TOML), or an OBJ file")
    pl.add_argument("--no-prune", action="store_true", help="the plan with every term forced on")
    pl.set_defaults(func=cmd_plan)

    c = sub.add_parser(
        "check",
        parents=[overrides, budget, strict],
        help="validate a scene without rendering it",
        description="Validate SCENE and report what it contains; renders nothing.",
    )
    c.add_argument("scene", metavar="SCENE", type=Path, help="scene file (TOML), or an OBJ file")
    c.set_defaults(func=cmd_check)

    w = sub.add_parser(
        "warmup",
        help="compile every kernel now, so that no later render waits for it",
        description="Compile (or load from Numba's cache) every kernel a render can use: each visibility "
        "path, shading mode and precision, the front end and the 8-bit encode. Later processes load "
        "them from the cache.",
    )
    w.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    w.set_defaults(func=cmd_warmup)

    sw = sub.add_parser(
        "sweep",
        parents=[overrides],
        help="render many variants of a scene: a parameter sweep or an animation's frames",
        description="Render the cartesian product of the -D values given as comma-separated lists "
        "(-D materials.m.shininess=3,5,10 -D render.shading=flat,phong), or the frames of the scene's "
        "[animation] (--frames 1..120), on a local process pool or a Dask scheduler. A -D with one "
        "value applies to every job.",
    )
    sw.add_argument("scene", metavar="SCENE", type=Path, help="scene file (TOML)")
    sw.add_argument("-o", "--output", metavar="PATTERN", required=True,
                    help="output path per job: {name} is a swept value (a key path's last name, e.g. {shininess}, "
                    "or the whole path), a run of # the frame number (frame_####.png)")
    sw.add_argument("--frames", metavar="FIRST..LAST", type=_frames_arg,
                    help="render the scene's [animation] at these frames (e.g. 1..120, or 'scene' for its own range)")
    sw.add_argument("--size", metavar="WxH", type=_size_arg, help="image size of every job, e.g. 320x240")
    sw.add_argument("--workers", metavar="N", type=_positive_int, help="local worker processes (default: one per core)")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="send the jobs to a running Dask scheduler (tcp://host:8786; needs the 'dist' extra)")
    sw.add_argument("--sheet", metavar="PNG", type=Path, help="also write a contact sheet: every image in a labelled grid")
    sw.add_argument("-q", "--quiet", action="store_true", help="print nothing but failures")
    sw.set_defaults(func=cmd_sweep)
    return parser


# --------------------------------------------------------------------------
# commands


class _Exit(Exception):
    """A user error already reported; carries the exit code."""

    def __init__(self, code: int):
        super().__init__(code)
        self.code = code


def _error(msg: str) -> None:
    print(f"{PROG}: {msg}", file=sys.stderr)


def _print_scene_error(exc: Exception) -> None:
    lines = getattr(exc, "errors", None) or str(exc).splitlines() or [type(exc).__name__]
    for line in lines:
        print(line, file=sys.stderr)


def _read_dict(path: Path) -> dict:
    from rasterizer.scene import read_scene_dict

    try:
        return read_scene_dict(path)
    except FileNotFoundError:
        _error(f"cannot open '{path}': no such file")
        raise _Exit(EX_NOINPUT) from None
    except IsADirectoryError:
        _error(f"cannot open '{path}': is a directory")
        raise _Exit(EX_NOINPUT) from None
    except PermissionError:
        _error(f"cannot open '{path}': permission denied")
        raise _Exit(EX_NOINPUT) from None


def _apply_all(d: dict, settings: list[tuple[str, Any]], overrides: list[tuple[str, str]]) -> None:
    # Flags first, then -D in command-line order, so the most explicit,
    # lowest-level setting has the last word.
    for key, value in settings:
        try:
            apply_override(d, key, value)
        except OverrideError as exc:
            _error(f"cannot apply command-line option to the scene: {exc}")
            raise _Exit(EX_DATAERR) from None
    for key, text in overrides:
        try:
            apply_override(d, key, parse_value(text))
        except OverrideError as exc:
            _error(f"bad override -D {key}={text}: {exc}")
            raise _Exit(EX_DATAERR) from None


def _strict_settings(d: dict) -> list[tuple[str, Any]]:
    """--strict: `strict = true` on every file object of the scene dict `d`."""
    objects = d.get("objects")
    if not isinstance(objects, list):
        return []  # validation reports it
    return [(f"objects[{i}].strict", True) for i, o in enumerate(objects) if isinstance(o, dict) and "file" in o]


def _load(path: Path, settings: list[tuple[str, Any]], overrides: list[tuple[str, str]], quiet: bool = False,
          allow_outside: bool = False, strict: bool = False):
    from rasterizer.scene import SceneError, scene_from_dict

    try:
        d = _read_dict(path)
        _apply_all(d, settings + (_strict_settings(d) if strict else []), overrides)
        scene = scene_from_dict(d, source=str(path), base_dir=path.parent, allow_outside=allow_outside)
    except SceneError as exc:
        _print_scene_error(exc)
        raise _Exit(EX_DATAERR) from None
    except MemoryError:
        _error(f"{path}: ran out of memory while reading the scene and its mesh files; "
               "split large meshes into smaller files or free memory")
        raise _Exit(EX_DATAERR) from None
    if not quiet:
        for warning in scene.warnings:
            print(f"warning: {warning}", file=sys.stderr)
    return scene


def _memory(scene, args, aovs=()):
    """Print the memory estimate against the budget; exit 65 when it is over."""
    from rasterizer import memory

    budget = args.max_memory if args.max_memory is not None else memory.default_budget()
    try:
        est = memory.check(scene, budget, aovs, source=str(args.scene))
    except memory.MemoryBudgetError as exc:
        _print_scene_error(exc)
        raise _Exit(EX_DATAERR) from None
    return est, budget


def _print_view_warnings(scene) -> None:
    """Clip planes that cut objects away, a scene without lights (`plan.view_warnings`)."""
    from rasterizer.plan import view_warnings

    for warning in view_warnings(scene):
        print(f"warning: {warning}", file=sys.stderr)


def _memory_line(est, budget) -> str:
    return f"memory: {est.describe()}, within the budget of {budget.describe()}"


def cmd_plan(args) -> int:
    scene = _load(args.scene, [], args.overrides, allow_outside=args.allow_outside, strict=args.strict)
    est, budget = _memory(scene, args)
    from rasterizer.plan import plan

    render_plan = plan(scene, prune=not args.no_prune)
    print(render_plan)
    _print_kernels(scene, render_plan, ())
    print(_memory_line(est, budget))
    return EX_OK


def _print_kernels(scene, render_plan, aovs) -> None:
    from rasterizer.pipeline import planned_kernels

    kernels = planned_kernels(scene, render_plan, aovs)
    print("kernels: " + (", ".join(kernels) if kernels else "none (NumPy only)"))


def cmd_check(args) -> int:
    scene = _load(args.scene, [], args.overrides, allow_outside=args.allow_outside, strict=args.strict)
    est, budget = _memory(scene, args)
    _print_view_warnings(scene)
    # An area light is its samples (`scene.area_lights`): counted once, its samples said.
    areas = {light.area_light for light in scene.lights if light.area_light is not None}
    samples = sum(1 for light in scene.lights if light.area_light is not None)
    lights = f"{len(scene.lights) - samples + len(areas)} lights" + (
        f" ({len(areas)} area, as {samples} sample lights)" if areas else "")
    print(
        f"{args.scene}: ok ({len(scene.objects)} objects, {lights}, "
        f"{len(scene.materials)} materials)"
    )
    print(_memory_line(est, budget))
    return EX_OK


class _Progress:
    """The pipeline's progress callback, drawn as one tqdm bar on stderr.

    `callback(stage, done, total)`: `stage` names what is running or just
    finished, `done` of `total` units are complete; `total` may change from
    call to call (per-stage units). tqdm's `delay` keeps quick renders quiet;
    the bar is created lazily so a disabled bar never imports tqdm.
    """

    def __init__(self, quiet: bool):
        self.enabled = not quiet and sys.stderr.isatty()
        self._bar = None

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total, delay=1.0, disable=not self.enabled, file=sys.stderr, leave=False, unit="step"
            )
        bar = self._bar
        try:
            if total != bar.total:
                bar.total = total
            bar.set_description_str(str(stage), refresh=False)
            # update(), unlike refresh(), honours `delay`.
            bar.update(done - bar.n)
        except (TypeError, ValueError):
            # A malformed progress report must not abort a render; drop the bar.
            self.close()
            self.enabled = False

    def clear(self) -> None:
        """Take the bar off the line so a message can be printed."""
        if self._bar is not None:
            self._bar.clear()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _check_output_path(out: Path, image: bool = True) -> None:
    # Fail before a long render, not after: a bad format, a missing or
    # read-only directory, a directory in the way.
    from rasterizer.image.write import OutputError, check_extension, check_writable

    if image:
        check_extension(out)
    parent = out.parent
    if not parent.is_dir():
        raise OutputError(f"cannot write '{out}': directory '{parent}' does not exist")
    check_writable(out)


def _in_worker(fn, *args, _detail: str = "no output was written", **kwargs):
    """`fn(*args, **kwargs)` in a worker thread, its result or exception
    passed back; the main thread only waits, so a signal is answered at
    once even while a kernel runs (kernels release the GIL). Interrupted
    while the worker runs: as the process entry point, stop any worker
    processes (`sweep`'s pool; each removes its temporary file) and exit at
    once with the signal's code, saying `_detail` (the worker thread cannot
    be stopped mid-kernel, and writes nothing itself); called in-process,
    raise and leave the worker to finish on its own."""
    import signal
    import threading

    from rasterizer import interrupts

    box: dict = {}

    def run() -> None:
        # Signals go to the main thread only: blocked here, and so in every
        # thread this one starts (Numba's, the compile notice's), they never
        # arrive inside LLVM or a kernel, whose code is not signal-safe (two
        # cold CI runs ended in SIGSEGV and SIGABRT on a signal mid-compile).
        if hasattr(signal, "pthread_sigmask"):
            signal.pthread_sigmask(signal.SIG_BLOCK, interrupts.SIGNALS)
        try:
            box["value"] = fn(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - handed to the main thread as is
            box["error"] = exc

    worker = threading.Thread(target=run, name="rasterizer-render", daemon=True)
    worker.start()
    try:
        # One blocking join, which a signal interrupts: the main thread runs
        # no Python code while the worker works (a join that woke every
        # 0.25 s allocated, and could set off a garbage collection beside
        # the worker's compile).
        worker.join()
    except (interrupts.Interrupted, KeyboardInterrupt) as exc:
        if _gc is not None and _gc.active:
            import gc
            import os

            # The process is about to exit: no collection may run here, beside
            # a worker that may be inside Numba's compiler (collected compiler
            # objects run finalizers that call into LLVM), and nothing is
            # imported that is not loaded already.
            gc.disable()
            compiler = sys.modules.get("rasterizer.background_compile")
            if compiler is not None:
                # A compile in its child process (`background_compile.run`), running or
                # about to start: stop it, and the waiting worker ends on its own with `Stopped`.
                compiler.stop_running()
                worker.join(2.0)
            multiprocessing = sys.modules.get("multiprocessing")
            children = multiprocessing.active_children() if multiprocessing is not None else []
            if children:
                _stop_children(children)
                worker.join(1.0)  # the pool's owner, its workers gone, shuts the pool down
            signum = exc.signum if isinstance(exc, interrupts.Interrupted) else 2
            if not worker.is_alive():  # a clean exit: nothing is left running
                if isinstance(exc, interrupts.Interrupted):
                    exc.detail = _detail
                raise
            _report_interrupt(signum, _detail)
            os._exit(128 + signum)
        raise
    if "error" in box:
        raise box["error"]
    return box.get("value")


def _stop_children(children) -> None:
    """Stop worker processes: SIGTERM first, so one that is writing removes
    its temporary file and exits; SIGKILL after half a second for those
    still inside a kernel (they are not writing)."""
    import time

    for child in children:
        child.terminate()
    deadline = time.monotonic() + 0.5
    for child in children:
        child.join(max(0.0, deadline - time.monotonic()))
    for child in children:
        if child.is_alive():
            child.kill()
            child.join(1.0)


def _report_interrupt(signum: int, detail: str) -> None:
    import signal

    try:
        name = signal.Signals(signum).name
    except ValueError:
        name = f"signal {signum}"
    print(f"{PROG}: interrupted by {name}" + (f"; {detail}" if detail else ""), file=sys.stderr, flush=True)
    sys.stdout.flush()


def _compile_for_later(scene, aovs, prune: bool, quiet: bool) -> None:
    """After a first run that rendered with NumPy: compile its kernels in the background (`background_compile`)."""
    from rasterizer import background_compile

    state = background_compile.start(scene, aovs, prune)
    if quiet:
        return
    said = {
        "started": "compiling them in the background for later runs",
        "busy": "another run is compiling kernels in the background; later runs will load them",
        "off": f"{background_compile.ENV_SWITCH}=0, so nothing compiles them: `{PROG} warmup` does",
    }[state]
    print(f"kernels not compiled yet: rendered with the NumPy path (the same pixels); {said}", file=sys.stderr)


def _compiling_notice(quiet: bool, progress):
    """What the command says, once, when kernels take longer to load than a cache load."""
    said = []

    def say() -> None:
        if quiet or said:
            return
        said.append(True)
        progress.clear()
        print("compiling kernels, first run only (later runs load them from Numba's cache; "
              "`rasterizer warmup` compiles them all ahead)", file=sys.stderr, flush=True)

    return say


def cmd_warmup(args) -> int:
    """Compile every kernel with a progress bar (`rasterizer.warmup.warm_all`)."""
    from rasterizer import warmup

    _modules_loaded()
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        bar = tqdm(total=1, file=sys.stderr, unit="kernel set", leave=False)

    def progress(name: str, done: int, total: int) -> None:
        if bar is None:
            return
        bar.total = total
        bar.set_description_str(name, refresh=False)
        bar.update(done - bar.n)

    try:
        # In the worker thread, as a render's compile is: a signal is answered
        # at once and the process exits without unwinding through Numba's
        # compiler (`_in_worker`).
        # In a child process (`background_compile.run`), so this process never
        # runs the compiler and a signal stops the child and exits at once.
        from rasterizer import background_compile

        started = time.perf_counter()
        code = _in_worker(background_compile.run, {"kind": "all"}, progress,
                          _detail="the kernels compiled so far are cached")
        if code != 0:  # the child failed: compile here, where its error is seen
            _in_worker(warmup.warm_all, progress, _detail="the kernels compiled so far are cached")
        seconds = time.perf_counter() - started
    finally:
        if bar is not None:
            bar.close()
    if not args.quiet:
        print(f"kernels ready ({len(warmup.every_plan())} kernel sets, front end and 8-bit encode) in "
              f"{seconds:.1f} s", file=sys.stderr)
    return EX_OK


def cmd_render(args) -> int:
    from rasterizer import __version__
    from rasterizer.image.write import OutputError
    from rasterizer.scene import SceneError

    out: Path = args.output if args.output is not None else Path(args.scene.stem + ".png")
    settings: list[tuple[str, Any]] = []
    if args.size is not None:
        settings += [("render.width", args.size[0]), ("render.height", args.size[1])]
    for name in ("shading", "visibility", "backend", "samples", "shading_precision"):
        value = getattr(args, name)
        if value is not None:
            settings.append((f"render.{name}", value))
    for name in ("exposure", "tone"):
        value = getattr(args, name)
        if value is not None:
            settings.append((f"render.output.{name}", value))
    aovs = args.aov or ()

    scene = _in_worker(_load, args.scene, settings, args.overrides, quiet=args.quiet,
                       allow_outside=args.allow_outside, strict=args.strict)
    # Over the memory budget: fail now, in well under a second, before Numba loads.
    _, budget = _memory(scene, args, aovs)
    if not args.quiet:
        _print_view_warnings(scene)
    try:
        _check_output_path(out)
        if aovs:
            from rasterizer.image.aovs import aov_path

            for name in aovs:
                _check_output_path(aov_path(out, name))
        if args.stats is not None:
            _check_output_path(args.stats, image=False)
    except OutputError as exc:
        _error(str(exc))
        return EX_CANTCREAT
    explained = None
    if args.explain_pixel is not None:
        explained = _explain_pixel(scene, args)
        if isinstance(explained, int):
            return explained

    # Numba loads here, in the worker too, so the main thread only waits: a
    # signal that landed mid-import of Numba or LLVM in the main thread left
    # their exit handlers to crash (seen once as SIGSEGV on a cold CI run);
    # interrupted in the worker, the process exits at once (`_in_worker`).
    import importlib

    render = _in_worker(importlib.import_module, "rasterizer.pipeline").render

    _modules_loaded()
    if args.explain:
        from rasterizer.plan import plan

        render_plan = plan(scene, prune=not args.no_prune)
        print(render_plan)
        _print_kernels(scene, render_plan, aovs)
    reference = None
    if args.reference is not None:
        from rasterizer.image.compare import load_reference

        try:
            reference = load_reference(args.reference, scene.render.output)
        except FileNotFoundError:
            _error(f"cannot open '{args.reference}': no such file")
            return EX_NOINPUT
        except (ValueError, OSError) as exc:
            _error(f"cannot read reference '{args.reference}': {exc}")
            return EX_DATAERR
    progress = _Progress(args.quiet)
    t0 = time.perf_counter()
    from rasterizer import warmup

    say_compiling = _compiling_notice(args.quiet, progress)
    png = out.suffix.lower() == ".png"
    # Asking for Numba by name (--backend numba) is asking to wait for its compile. So is writing
    # raw floats (.npy, .pfm, the lighting terms): the NumPy path's colours can differ from Numba's
    # in the last bit (supersampled scenes, docs/performance.md "First run"), which quantized PNG
    # bytes never show, but float files would.
    raw_floats = not png or any(_LIGHT_TERM.fullmatch(a) or a in TERM_CHOICES for a in aovs)
    first_run = "compile" if args.backend == "numba" or raw_floats else args.first_run

    def render_and_warm_encode(run_first=first_run):
        with warmup.compile_notice(say_compiling):
            result = render(scene, progress=progress, aovs=aovs, prune=not args.no_prune, max_memory=budget,
                            first_run=run_first)
            if png:
                result.stats["time"]["compile"] = result.stats["time"].get("compile", 0.0) + warmup.warm_encode(run_first)
        return result

    def compile_then_render():
        """--first-run compile: what is not in the cache compiles in a child
        process (`background_compile.run`), never in this one, then the render loads it."""
        from rasterizer import background_compile

        try:
            with warmup.cache_only():
                return render_and_warm_encode("compile")
        except warmup.WouldCompile:
            pass
        say_compiling()
        started = time.perf_counter()
        background_compile.run(background_compile.scene_job(scene, aovs, not args.no_prune))
        compiled = time.perf_counter() - started
        result = render_and_warm_encode("compile")  # from the cache (or compiling here what the child could not)
        result.stats["time"]["compile"] = result.stats["time"].get("compile", 0.0) + compiled
        return result

    try:
        result = _in_worker(compile_then_render if first_run == "compile" else render_and_warm_encode)
    except SceneError as exc:
        # Problems only the pipeline can see (e.g. a mesh file that fails to parse).
        _print_scene_error(exc)
        return EX_DATAERR
    except MemoryError:
        # The estimate is a bound, but other programs take memory too.
        from rasterizer.memory import estimate

        _error(f"{args.scene}: ran out of memory while rendering (estimated {estimate(scene, aovs).describe()}); "
               "memory may have been taken since the render started: lower --max-memory, or make the image, "
               "samples, A-buffer layers or meshes smaller")
        return EX_DATAERR
    finally:
        progress.close()
    wall = time.perf_counter() - t0

    timings = args.metadata == "timings"
    from rasterizer import interrupts
    from rasterizer.image.write import commit_together

    try:
        items = result.writers(out, aovs, metadata={"Software": f"{PROG} {__version__}"}, timings=timings)
        if args.stats is not None:
            items.append(_stats_writer(args.stats, result.stats))
        written = commit_together(items)
    except OutputError as exc:
        _error(str(exc))
        return EX_CANTCREAT
    except interrupts.Interrupted as exc:
        exc.detail = ("the outputs were written before it" if exc.after_section
                      else "the outputs were left as they were")
        raise
    aov_paths = written[1:1 + len(aovs)]

    if not args.quiet:
        times = (result.stats or {}).get("time", {}) or {}
        h, w = result.rgb.shape[:2]
        msg = f"wrote {out} ({w}x{h}) in {float(times.get('render', wall)):.2f} s"
        if "compile" in times:
            msg += f" (compile {float(times['compile']):.2f} s)"
        print(msg, file=sys.stderr)
        if aov_paths:
            print("wrote " + ", ".join(str(p) for p in aov_paths), file=sys.stderr)
    if (result.stats or {}).get("first_run"):
        _compile_for_later(scene, aovs, not args.no_prune, args.quiet)
    if explained is not None:
        _print_explanation(explained, result)
    if reference is not None:
        from rasterizer.image.compare import image_errors

        try:
            err = image_errors(result.rgb, reference, scene.render.output,
                               display_referred=args.reference.suffix.lower() == ".png")
        except ValueError as exc:
            _error(f"cannot compare with '{args.reference}': {exc}")
            return EX_DATAERR
        times = (result.stats or {}).get("time", {}) or {}
        print(
            f"reference {args.reference}: RMSE {err['rmse']:.6f}, max error {err['max_error']:.6f}, "
            f"PSNR {err['psnr']:.2f} dB, render {float(times.get('render', wall)):.3f} s"
        )
    return EX_OK


def _explain_pixel(scene, args):
    """`rasterizer.explain` of the --explain-pixel pixel (NumPy only, before the
    render), or the exit code of a pixel outside the image (docs/explain.md)."""
    x, y = args.explain_pixel
    width, height = scene.render.width, scene.render.height
    if x >= width or y >= height:
        _error(f"--explain-pixel {x},{y} is outside the {width}x{height} image (X in 0..{width - 1}, "
               f"Y in 0..{height - 1})")
        return EX_USAGE
    from rasterizer.explain import explain

    try:
        return _in_worker(explain, scene, x, y, prune=not args.no_prune)
    except ValueError as exc:  # a ray-cast scene
        _error(f"--explain-pixel: {exc}")
        return EX_USAGE


def _print_explanation(explained, result) -> None:
    """The explanation, then the rendered pixel it explains (stdout)."""
    import numpy as np

    x, y = explained.x, explained.y
    rendered = result.rgb[y, x]
    byte = tuple(int(v) for v in result.to_uint8()[y, x])
    face = int(result.face[y, x])
    gap = float(np.abs(np.asarray(explained.rgb_linear) - rendered).max())
    # The NumPy and Numba backends' exp and pow may round the last bit differently.
    eps = float(np.finfo(np.float32 if explained.precision == "float32" else np.float64).eps)
    if explained.face != face or gap > 4 * eps * max(1.0, float(np.abs(rendered).max())):
        verdict = "DIFFERS from the explanation"
    elif gap:
        verdict = f"the same as explained to {gap:.1e} (the backends' exp and pow round differently)"
    else:
        verdict = "the same as explained"
    print(explained)
    print(f"rendered pixel ({x}, {y}): linear ({', '.join(f'{float(v):.6g}' for v in rendered)}), 8-bit {byte}, "
          f"face {face}: {verdict}")


def cmd_sweep(args) -> int:
    """Many jobs from one scene file (`rasterizer.jobs`), a summary, exit 1 if any failed."""
    from rasterizer.overrides import split_values

    fixed: dict[str, Any] = {}
    axes: dict[str, list[Any]] = {}
    if args.size is not None:
        fixed.update({"render.width": args.size[0], "render.height": args.size[1]})
    for key, text in args.overrides:
        try:
            values = [parse_value(v) for v in split_values(text)]
        except OverrideError as exc:
            _error(f"bad override -D {key}={text}: {exc}")
            return EX_DATAERR
        if len(values) == 1:
            fixed[key] = values[0]
        else:
            axes[key] = values
    if args.frames is not None and axes:
        _error("--frames renders the scene's animation; give -D lists (a sweep) or --frames, not both")
        return EX_USAGE
    # The scene itself, with the fixed overrides, must be valid before any job runs.
    base = _load(args.scene, list(fixed.items()), [], quiet=args.quiet,
                 allow_outside=args.allow_outside)
    from rasterizer import jobs as J
    from rasterizer.scene import SceneError

    try:
        if args.frames is not None:
            frames = args.frames
            if frames == "scene":
                if base.animation is None or base.animation.frames is None:
                    _error(f"{args.scene}: --frames scene needs animation.frames = [first, last] in the scene")
                    return EX_DATAERR
                frames = base.animation.frames
            job_list = J.frame_jobs(args.scene, range(frames[0], frames[1] + 1), args.output, fixed=fixed,
                                    allow_outside=args.allow_outside)
        else:
            job_list = J.sweep_jobs(args.scene, axes, args.output, fixed=fixed, allow_outside=args.allow_outside)
    except OverrideError as exc:
        _error(str(exc))
        return EX_USAGE
    except SceneError as exc:
        _print_scene_error(exc)
        return EX_DATAERR

    executor, where, client = None, f"{min(args.workers or J.cores(), len(job_list))} local worker(s)", None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            _error("--scheduler needs Dask's distributed package: pip install 'rasterizer[dist]'")
            return EX_UNAVAILABLE
        try:
            client = Client(args.scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            _error(f"cannot reach the Dask scheduler at {args.scheduler}: {exc}")
            return EX_UNAVAILABLE
        executor, where = client.get_executor(), f"Dask scheduler {args.scheduler}"
    start = time.perf_counter()
    try:
        results = _in_worker(J.render_many, job_list, executor, workers=args.workers,
                             progress=False if args.quiet else None,
                             _detail="the jobs written before it stay, none is left half-written")
    finally:
        if client is not None:
            client.close()
    failed = [r for r in results if not r.ok]
    for r in failed:
        first, *rest = (r.error or "failed").splitlines()
        print(f"failed: {r.job.label}: {first}", file=sys.stderr)
        for line in rest:
            print(f"  {line}", file=sys.stderr)
    if args.sheet is not None:
        from rasterizer.image.write import OutputError

        try:
            _write_sheet(args.sheet, results, axes)
        except OutputError as exc:
            _error(str(exc))
            return EX_CANTCREAT
    if not args.quiet:
        msg = (f"sweep: {len(results)} job(s), {len(results) - len(failed)} written, {len(failed)} failed, "
               f"in {time.perf_counter() - start:.1f} s on {where}")
        print(msg + (f"; contact sheet {args.sheet}" if args.sheet is not None else ""), file=sys.stderr)
    return EX_JOBS_FAILED if failed else EX_OK


def _stats_writer(path: Path, stats: dict):
    """(path, write) of the render's stats as JSON, the sidecar that keeps
    timings out of the PNG, committed with the image (`commit_together`)."""
    import json

    data = (json.dumps(stats, indent=2, sort_keys=True, default=str) + "\n").encode("utf-8")
    return path, lambda f: f.write(data)


def _write_sheet(path: Path, results, axes: dict) -> None:
    """The contact sheet of a sweep's written images: one column per value
    of the last swept key (a frame sequence: a near-square grid)."""
    import math

    import numpy as np
    from PIL import Image

    from rasterizer.image.sheet import contact_sheet, write_sheet
    from rasterizer.jobs import short_label

    tiles = []
    for r in results:
        tiles.append(np.asarray(Image.open(r.outputs[0]).convert("RGB")) if r.ok and r.outputs else None)
    columns = len(axes[list(axes)[-1]]) if axes else math.ceil(math.sqrt(len(results)))
    write_sheet(path, contact_sheet(tiles, [short_label(r.job, axes) for r in results], columns))


# --------------------------------------------------------------------------


class _ShortLivedGC:
    """Garbage-collector settings for one command run as its own process.

    Importing NumPy and Numba and loading the cached kernels allocate
    hundreds of thousands of long-lived objects, and CPython's collector
    traverses them again and again as they pile up (about 0.1 s of a warm
    render), then once more at interpreter shutdown (about 0.15 s). So, as
    the process entry point: no collections while the modules load, the
    loaded modules frozen out of every later collection (`gc.freeze`), a
    higher threshold for the render (a cold-cache compile still collects,
    so its memory stays bounded), and everything frozen before exit so
    shutdown has nothing left to traverse. Called with an explicit `argv`
    (tests, other programs) nothing changes; settings are restored at the
    end in any case.
    """

    THRESHOLD = (50_000, 20, 20)

    def __init__(self, active: bool):
        import gc

        self.gc = gc
        self.active = active
        if active:
            self.enabled = gc.isenabled()
            self.threshold = gc.get_threshold()
            gc.disable()

    def loaded(self) -> None:
        """The modules a render needs are imported: freeze them, collect again."""
        if self.active:
            self.gc.freeze()
            self.gc.set_threshold(*self.THRESHOLD)
            if self.enabled:
                self.gc.enable()

    def finish(self) -> None:
        if self.active:
            self.gc.freeze()
            self.gc.set_threshold(*self.threshold)
            if self.enabled:
                self.gc.enable()
            self.active = False


_gc: _ShortLivedGC | None = None


def _modules_loaded() -> None:
    if _gc is not None:
        _gc.loaded()


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status instead of exiting.

    Without `argv` (the `rasterizer` script, `python -m rasterizer`) this is
    the process entry point and tunes the garbage collector for a short-lived
    process (`_ShortLivedGC`); with an explicit `argv` it changes nothing global.
    """
    import contextlib

    from rasterizer import interrupts

    global _gc
    entry = argv is None and _gc is None
    outer, _gc = _gc, _ShortLivedGC(entry)
    try:
        # As the process entry point, SIGTERM and SIGHUP raise like Ctrl-C
        # does, so cleanup runs and the exit code names the signal.
        with interrupts.handling() if entry else contextlib.nullcontext():
            parser = build_parser()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:
                # --help / --version exit 0, usage errors 2; return, don't exit,
                # so main() is callable from tests and other programs.
                return exc.code if isinstance(exc.code, int) else (EX_OK if exc.code is None else EX_USAGE)
            return args.func(args)
    except _Exit as exc:
        return exc.code
    except (interrupts.Interrupted, KeyboardInterrupt) as exc:
        signum = exc.signum if isinstance(exc, interrupts.Interrupted) else 2
        _report_interrupt(signum, getattr(exc, "detail", "") or "no output was written")
        return 128 + signum
    finally:
        _gc.finish()
        _gc = outer


if __name__ == "__main__":
    sys.exit(main())
