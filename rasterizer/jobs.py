"""Many renders at once: frames and parameter sweeps, on a local process pool or any executor.

A `Job` is a scene (a scene file, a scene dict, or a validated `Scene`), the
overrides that make it this job (key path -> value, as `-D` sets them) and
where its image goes. `render_many(jobs)` runs them:

- with no executor, on a local process pool sized to the machine (each
  worker's Numba threads share the cores: `workers` x threads <= cores);
- with any `concurrent.futures.Executor`: a `ThreadPoolExecutor`, a
  `ProcessPoolExecutor`, or Dask's (`distributed.Client(address)
  .get_executor()`), so one call runs on a laptop or a cluster. A Dask
  cluster's workers need this package installed and the scene files (and
  output directory) on a file system they share with the caller.

Jobs are independent and deterministic: a job's image is a function of its
scene and overrides only, and files are written without timings
(`Result.save`'s default), so the same job gives the same bytes in whatever
process, thread or machine runs it.

Kernels are compiled once, before the fan-out: the first job of each kind
(visibility, shading mode, precision, backend, AOVs) runs in the calling
process first, which compiles or loads its kernels and fills Numba's disk
cache, so workers on this machine load them instead of all compiling at once.

A job that fails (a bad override value, an unreadable mesh, an unwritable
output) is reported in its `JobResult` with its overrides and the error
message; the others still run. `sweep_jobs` builds the cartesian product of
override values; `frame_jobs` the frames of a scene's [animation].
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rasterizer.overrides import OverrideError, apply_override, parse_key_path


@dataclass(frozen=True)
class Job:
    """One render: `scene` (a scene file path, a scene dict, or a `Scene`),
    `overrides` (key path -> value, applied to the scene dict before
    validation; on a `Scene` only `render.*` keys), `output` (an image path,
    or None to get the 8-bit pixels back in the `JobResult`), `aovs` (names,
    as `render(aovs=...)`, saved beside the output) and `name` (a label;
    default: the overrides as `key=value`)."""

    scene: Any
    overrides: Mapping[str, Any] = field(default_factory=dict)
    output: str | Path | None = None
    aovs: tuple[str, ...] = ()
    name: str = ""
    base_dir: str | Path | None = None  # where a scene dict's relative paths resolve
    allow_outside: bool = False  # may the scene read files outside its tree (`scene.files`)

    @property
    def label(self) -> str:
        if self.name:
            return self.name
        if self.overrides:
            return " ".join(f"{k}={_text(v)}" for k, v in self.overrides.items())
        return str(self.output if self.output is not None else self.scene if isinstance(self.scene, (str, Path))
                   else "job")


@dataclass(frozen=True)
class JobResult:
    """What became of a job: `ok`, the files written (`outputs`, the image
    first), the sha256 of the image file's bytes, its size, the seconds the
    job took where it ran, the 8-bit pixels when the job had no output path,
    and the error message of a failed job."""

    job: Job
    ok: bool
    outputs: tuple[str, ...] = ()
    sha256: str | None = None
    size: tuple[int, int] | None = None
    seconds: float = 0.0
    pixels: Any = None
    error: str | None = None


def _text(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_text(x) for x in value) + "]"
    return str(value).lower() if isinstance(value, bool) else str(value)


# --------------------------------------------------------------------------
# Running one job (in whatever process the executor chose)


def job_scene(job: Job):
    """The job's validated `Scene`, with its overrides applied; and the render
    keyword overrides left for `render()` (a `Scene` job's `render.*` keys)."""
    from rasterizer.scene import read_scene_dict, scene_from_dict
    from rasterizer.scene.errors import SceneError
    from rasterizer.scene.schema import Scene

    if isinstance(job.scene, Scene):
        kw = {}
        for key, value in job.overrides.items():
            steps = parse_key_path(key)
            if len(steps) != 2 or steps[0] != "render" or not isinstance(steps[1], str):
                raise SceneError([f"{job.scene.source}: override {key}: a Scene object takes only render.* "
                                  "overrides; pass the scene file or dict to override other values"])
            kw[steps[1]] = value
        return job.scene, kw
    if isinstance(job.scene, Mapping):
        d, source, base = copy.deepcopy(dict(job.scene)), "<dict>", job.base_dir
    else:
        path = Path(job.scene)
        d, source, base = read_scene_dict(path), str(path), path.parent
    for key, value in job.overrides.items():
        try:
            apply_override(d, key, copy.deepcopy(value))
        except OverrideError as exc:
            raise SceneError([f"{source}: override {key}={_text(value)}: {exc}"]) from None
    return scene_from_dict(d, source=source, base_dir=base, allow_outside=job.allow_outside), {}


def run_job(job: Job) -> JobResult:
    """Render one job and write its files; never raises for the job's own
    problems (they become the result's `error`)."""
    if not _in_pool_worker:
        return _run_job(job)
    from rasterizer import interrupts

    try:
        return _run_job(job)
    except interrupts.Interrupted as exc:
        # Stopped by the pool's owner (a signal): the job's temporary files
        # are already removed on the way here. Leave the process now, or the
        # pool's loop would report the exception and take the next job.
        os._exit(exc.exit_code)


def _run_job(job: Job) -> JobResult:
    start = time.perf_counter()
    from rasterizer.image.write import OutputError
    from rasterizer.scene.errors import SceneError

    try:
        scene, kw = job_scene(job)
        from rasterizer.pipeline import render

        result = render(scene, aovs=job.aovs, **kw)
        height, width = result.rgb.shape[:2]
        if job.output is None:
            pixels = result.to_uint8().copy()
            return JobResult(job, True, (), hashlib.sha256(pixels.tobytes()).hexdigest(), (width, height),
                             time.perf_counter() - start, pixels)
        out = Path(job.output)
        out.parent.mkdir(parents=True, exist_ok=True)
        from rasterizer.image.write import commit_together

        written = commit_together(result.writers(out, job.aovs))
        digest = hashlib.sha256(Path(written[0]).read_bytes()).hexdigest()
        return JobResult(job, True, tuple(str(p) for p in written), digest, (width, height),
                         time.perf_counter() - start)
    except SceneError as exc:
        message = "\n".join(getattr(exc, "errors", None) or [str(exc)])
    except (OutputError, OSError) as exc:
        message = str(exc)
    except Exception as exc:  # a bug, not the job's input: reported, and the sweep goes on
        message = f"internal error: {type(exc).__name__}: {exc}"
    return JobResult(job, False, seconds=time.perf_counter() - start, error=message)


def _kind(job: Job) -> tuple:
    """Which kernels a job needs, as far as its settings tell (jobs of one
    kind share their compiled kernels)."""
    try:
        scene, kw = job_scene(job)
    except Exception:
        return ("invalid", id(job))
    r = scene.render
    return (kw.get("visibility", r.visibility), kw.get("shading", r.shading),
            kw.get("shading_precision", r.shading_precision), kw.get("backend", r.backend), tuple(job.aovs))


# --------------------------------------------------------------------------
# Local pool


def cores() -> int:
    """CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _worker_start(numba_threads: int) -> None:
    """A pool worker's first act: its share of the cores for Numba's
    threads, set before Numba is imported; and SIGTERM, SIGHUP and SIGINT
    raised as exceptions, so a worker stopped mid-write removes its
    temporary file (`interrupts`)."""
    global _in_pool_worker
    os.environ["NUMBA_NUM_THREADS"] = str(numba_threads)
    from rasterizer import interrupts

    interrupts.install()
    _in_pool_worker = True


#: True in a `local_pool` worker process (set by its initializer).
_in_pool_worker = False


def local_pool(workers: int | None = None) -> Executor:
    """A process pool of `workers` (default: one per core), each worker's
    Numba threads the cores divided among them. New processes are spawned,
    not forked (a fork of a process running Numba's threads is unsafe)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    n = max(1, int(workers) if workers else cores())
    threads = max(1, cores() // n)
    _quiet_resource_tracker()
    return ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_start, initargs=(threads,))


def _quiet_resource_tracker() -> None:
    """Start multiprocessing's resource tracker (the spawn pool's semaphores
    register with it) with its stderr on the null device. When a sweep is
    interrupted the command exits at once, and the tracker, releasing the
    pool's semaphores as it should, warned about each on the terminal after
    the command's one line (seen in a clean-clone CI run)."""
    from multiprocessing import resource_tracker

    devnull = os.open(os.devnull, os.O_WRONLY)
    saved = os.dup(2)
    try:
        os.dup2(devnull, 2)  # the tracker inherits fd 2 as its stderr
        resource_tracker.ensure_running()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


# --------------------------------------------------------------------------
# Many jobs


class _Bar:
    """Progress on stderr: tqdm with jobs done, failed and the ETA (off when
    stderr is not a terminal, unless asked for), or the caller's callback
    `progress(done, failed, total)`."""

    def __init__(self, progress, total: int):
        self.callback = progress if callable(progress) else None
        self.done = self.failed = 0
        self.total = total
        self.bar = None
        show = sys.stderr.isatty() if progress is None else progress is True
        if self.callback is None and show:
            from tqdm import tqdm

            self.bar = tqdm(total=total, file=sys.stderr, unit="job", leave=False, dynamic_ncols=True)

    def update(self, result: JobResult) -> None:
        self.done += 1
        self.failed += not result.ok
        if self.callback is not None:
            self.callback(self.done, self.failed, self.total)
        if self.bar is not None:
            self.bar.set_postfix_str(f"{self.failed} failed", refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def render_many(jobs: Iterable[Job | str | Path], executor: Executor | None = None, *, workers: int | None = None,
                progress: bool | Callable[[int, int, int], None] | None = None,
                warm: bool = True) -> list[JobResult]:
    """Run every job; return their results in the jobs' order.

    `executor`: any `concurrent.futures.Executor` (None: `local_pool(workers)`,
    shut down at the end). `progress`: None shows a bar when stderr is a
    terminal, True always, False never, or a callable
    `progress(done, failed, total)`. `warm`: run the first job of each kind
    here first, so its kernels are compiled once (module docstring)."""
    jobs = [j if isinstance(j, Job) else Job(scene=j) for j in jobs]
    results: list[JobResult | None] = [None] * len(jobs)
    bar = _Bar(progress, len(jobs))
    try:
        pending = list(range(len(jobs)))
        if warm:
            first_of_kind: dict[tuple, int] = {}
            for i in pending:
                first_of_kind.setdefault(_kind(jobs[i]), i)
            for i in first_of_kind.values():
                results[i] = run_job(jobs[i])
                bar.update(results[i])
            pending = [i for i in pending if results[i] is None]
        if pending:
            own = executor is None
            pool = local_pool(min(workers or cores(), len(pending))) if own else executor
            try:
                futures = {pool.submit(run_job, jobs[i]): i for i in pending}
                for future in as_completed(futures):
                    i = futures[future]
                    try:
                        results[i] = future.result()
                    except Exception as exc:  # the executor lost the job (a worker died)
                        results[i] = JobResult(jobs[i], False, error=f"the executor failed: {type(exc).__name__}: {exc}")
                    bar.update(results[i])
            except BaseException:
                # Interrupted (or an unexpected error): start nothing more;
                # the jobs already written stay, each one whole.
                for future in futures:
                    future.cancel()
                if own:
                    pool.shutdown(wait=False, cancel_futures=True)
                    own = False
                raise
            finally:
                if own:
                    pool.shutdown()
    finally:
        bar.close()
    return results  # type: ignore[return-value]


# --------------------------------------------------------------------------
# Building job lists: sweeps and frames


def sweep_jobs(scene, axes: Mapping[str, Sequence[Any]], output: str | None, *,
               fixed: Mapping[str, Any] | None = None, aovs: tuple[str, ...] = (),
               allow_outside: bool = False) -> list[Job]:
    """The cartesian product of `axes` (key path -> values), first axis
    slowest, each with the `fixed` overrides too. `output` names each job's
    file from its values: `{shininess}` (a key path's last name) or
    `{materials.red.shininess}` (the whole path); None: no files."""
    fixed = dict(fixed or {})
    keys = list(axes)
    for key in keys:
        parse_key_path(key)
    jobs = []
    for values in itertools.product(*(axes[k] for k in keys)):
        chosen = dict(zip(keys, values))
        out = fill_pattern(output, chosen) if output is not None else None
        jobs.append(Job(scene=scene, overrides={**fixed, **chosen}, output=out, aovs=aovs,
                        name=" ".join(f"{k}={_text(v)}" for k, v in chosen.items()), allow_outside=allow_outside))
    _check_distinct(jobs, output)
    return jobs


def frame_jobs(scene_path, frames: Sequence[int], output: str, *, fixed: Mapping[str, Any] | None = None,
               aovs: tuple[str, ...] = (), allow_outside: bool = False) -> list[Job]:
    """One job per frame of the scene file's [animation]: the animated values
    at that frame set as overrides (after `fixed`). `output`: `####` becomes
    the frame number padded to as many digits (`frame_####.png`), `{frame}`
    the plain number."""
    from rasterizer.scene import read_scene_dict, scene_from_dict
    from rasterizer.scene.errors import SceneError

    path = Path(scene_path)
    d = read_scene_dict(path)
    scene = scene_from_dict(d, source=str(path), base_dir=path.parent, allow_outside=allow_outside)
    if scene.animation is None or not scene.animation.tracks:
        raise SceneError([f"{path}: animation: --frames needs an [animation.keyframes] table in the scene"])
    jobs = []
    for frame in frames:
        out = fill_pattern(output, {"frame": frame}, frame=frame)
        overrides = {**dict(fixed or {}), **scene.animation.overrides(frame)}
        jobs.append(Job(scene=path, overrides=overrides, output=out, aovs=aovs, name=f"frame {frame}",
                        allow_outside=allow_outside))
    _check_distinct(jobs, output)
    return jobs


_FIELD = re.compile(r"\{([^{}]+)\}")
_HASHES = re.compile(r"#+")


def fill_pattern(pattern: str, values: Mapping[str, Any], frame: int | None = None) -> str:
    """`pattern` with `{name}` replaced by the value of the key path whose
    last name (or whole path) is `name`, and a run of `#` by the frame
    number padded to its length. Values become file-name safe text."""
    by_name: dict[str, list[str]] = {}
    for key in values:
        steps = parse_key_path(key) if key != "frame" else ["frame"]
        last = [s for s in steps if isinstance(s, str)][-1]
        by_name.setdefault(last, []).append(key)
        by_name.setdefault(key, []).append(key)

    def field_value(m: re.Match) -> str:
        name = m.group(1).strip()
        keys = by_name.get(name)
        if not keys:
            raise OverrideError(f"output pattern field {{{name}}} names no swept value (have: "
                                + ", ".join(sorted(values)) + ")")
        if len(set(keys)) > 1:
            raise OverrideError(f"output pattern field {{{name}}} is ambiguous ({', '.join(keys)}): use the whole key path")
        return _file_safe(_text(values[keys[0]]))

    text = _FIELD.sub(field_value, pattern)
    if frame is not None:
        text = _HASHES.sub(lambda m: f"{frame:0{len(m.group(0))}d}", text)
    return text


def short_label(job: Job, axes: Mapping[str, Any]) -> str:
    """The job's swept values by the last names of their key paths
    (`shininess=3 shading=flat`; a whole path where two end alike): a
    contact sheet's caption. A job of no axes keeps its label."""
    keys = [k for k in axes if k in job.overrides]
    if not keys:
        return job.label
    last = {k: [s for s in parse_key_path(k) if isinstance(s, str)][-1] for k in keys}
    names = list(last.values())
    return " ".join(f"{last[k] if names.count(last[k]) == 1 else k}={_text(job.overrides[k])}" for k in keys)


def _file_safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]+", "_", text).strip("_") or "_"


def _check_distinct(jobs: list[Job], output: str | None) -> None:
    if output is None:
        return
    seen: dict[str, str] = {}
    for job in jobs:
        key = str(job.output)
        if key in seen:
            raise OverrideError(f"output pattern '{output}' gives '{key}' to both '{seen[key]}' and '{job.label}': "
                                "name every swept value in it ({name} fields, #### for frames)")
        seen[key] = job.label


__all__ = ["Job", "JobResult", "cores", "fill_pattern", "frame_jobs", "job_scene", "local_pool", "render_many",
           "run_job", "short_label", "sweep_jobs"]
