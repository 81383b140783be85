"""Interruptions: SIGINT, SIGTERM and SIGHUP as exceptions, and sections they must not split.

A process killed by SIGTERM's or SIGHUP's default action runs no cleanup:
an image being written stays behind as a temporary file. `handling()`
(the command line's entry point) turns the three signals into an
`Interrupted` exception in the main thread, so `finally` blocks and the
atomic writers' cleanup run, and the command exits with 128 + the signal
number, as shells report a death by that signal: 130 for SIGINT, 143 for
SIGTERM, 129 for SIGHUP.

`deferred()` marks a short section that must run to its end once started:
committing a render's outputs (renaming the finished temporary files over
the targets, `image.write.commit_together`). A signal that arrives inside
it is held and delivered, to whatever handler was installed, as the
section ends. Only the main thread can install handlers; elsewhere the
section runs as is (Python delivers signals to the main thread only).

Standard library only: the command line imports this before anything heavy.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading

#: The signals a render answers, with their exit codes (128 + signal number).
SIGNALS = tuple(s for s in (getattr(signal, n, None) for n in ("SIGINT", "SIGTERM", "SIGHUP")) if s is not None)


class Interrupted(BaseException):
    """The process received SIGINT, SIGTERM or SIGHUP.

    A BaseException, like KeyboardInterrupt, so `except Exception` clauses
    do not swallow it on its way to the command's exit."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)
        #: True when it was held by `deferred()` and delivered after the section completed.
        self.after_section = False
        #: What the interrupted command had or had not done, for its one-line message.
        self.detail = ""

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


#: Python functions that native code calls back: llvmlite's object-cache
#: hooks, which LLVM calls while Numba compiles (package, function name). An
#: exception raised inside them cannot cross the C frames: Python prints
#: "Exception ignored on calling ctypes callback function" and a traceback,
#: drops it, and the compile goes on as if the signal had never come.
_NATIVE_CALLBACKS = (("llvmlite", "_raw_object_cache_notify"), ("llvmlite", "_raw_object_cache_getbuffer"))
#: Seconds before a signal that arrived inside such a callback is sent again.
RESEND_AFTER = 0.02


def _raise(signum, frame):
    if _inside_native_callback(frame):
        _resend_later(signum)
        return
    raise Interrupted(signum)


def _inside_native_callback(frame) -> bool:
    """Whether `frame` runs inside one of `_NATIVE_CALLBACKS`: it, or a frame
    that called it, is one of them."""
    while frame is not None:
        code = frame.f_code
        path = code.co_filename.replace("\\", "/")
        if any(code.co_name == name and f"/{package}/" in path for package, name in _NATIVE_CALLBACKS):
            return True
        frame = frame.f_back
    return False


def _resend_later(signum: int) -> None:
    """Send `signum` to this process again shortly, from a timer thread: by
    then the callback has returned (they are short), and the handler raises
    `Interrupted` where it can propagate."""
    timer = threading.Timer(RESEND_AFTER, os.kill, (os.getpid(), signum))
    timer.daemon = True
    timer.start()


def _in_main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def handling():
    """Within the block, each of `SIGNALS` raises `Interrupted` in the main thread."""
    if not _in_main_thread():
        yield
        return
    previous = {s: signal.signal(s, _raise) for s in SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def install() -> None:
    """For the rest of the process, each of `SIGNALS` raises `Interrupted`
    (a worker process's entry; main thread only)."""
    if _in_main_thread():
        for s in SIGNALS:
            signal.signal(s, _raise)
        # A process started from a thread that blocks them (the command
        # line's worker) inherits the block: lift it here.
        if hasattr(signal, "pthread_sigmask"):
            signal.pthread_sigmask(signal.SIG_UNBLOCK, SIGNALS)


@contextlib.contextmanager
def deferred():
    """Hold SIGINT, SIGTERM and SIGHUP until the block ends, then deliver the first one."""
    if not _in_main_thread():
        yield
        return
    held: list[int] = []
    previous = {s: signal.signal(s, lambda signum, frame: held.append(signum)) for s in SIGNALS}
    completed = False
    try:
        yield
        completed = True
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if held:
            try:
                _deliver(held[0], previous[held[0]])
            except Interrupted as exc:
                exc.after_section = completed
                raise


def _deliver(signum: int, handler) -> None:
    """Act on a held signal as `handler`, the one installed before the section, would have."""
    if callable(handler):
        handler(signum, None)
    elif handler == signal.SIG_DFL:
        # The default action (terminate): raise the signal again, now unheld,
        # in this thread (raise(3)), so it acts before the next line runs; a
        # signal sent to the process may be taken by another thread, later.
        signal.raise_signal(signum)
    # SIG_IGN: ignored, as it would have been.


__all__ = ["Interrupted", "SIGNALS", "handling", "install", "deferred"]
