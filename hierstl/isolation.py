"""Call a function in a child process with a time limit: the library's one runner for that.

:func:`run_in_child` runs ``function(*args, **kwargs)`` in a fresh child process and waits at
most ``timeout`` seconds. Whatever the function does, the caller gets an :class:`Outcome` and
the child is gone when it returns:

* it returned → ``status "ok"``, :attr:`Outcome.value` is the return value;
* it raised (any exception, also ``SystemExit``, ``KeyboardInterrupt`` or a ``MemoryError``
  under ``memory_limit``) or its return value cannot be sent back (not picklable) →
  ``status "error"``, :attr:`Outcome.message` is ``Type: message (at file:line in function)``
  of the innermost frame;
* the process died without a result (segmentation fault, ``os._exit``, a signal such as the
  kernel's out-of-memory kill) → ``status "crashed"``, the message says how
  (``"was killed by SIGSEGV"``, ``"exited with status 3"``);
* no result within ``timeout`` → ``status "timeout"``; the child is killed (SIGKILL) and
  reaped before the call returns;
* the caller's ``cancelled()`` (asked about once a second while waiting) says yes →
  ``status "cancelled"``; the child is killed and reaped likewise.

In addition the child ends itself (``SIGALRM``, whose default action the kernel carries out
even inside compiled code) ``backstop`` seconds after its time limit, and on Linux it is
killed (SIGKILL, ``PR_SET_PDEATHSIG``) as soon as the process that started it dies, so that no
child outlives a caller that was itself killed while waiting.

With ``capture=True`` the child's standard output and error (file descriptors 1 and 2, so also
what compiled code and its own children print) go to temporary files instead of the caller's
streams; :attr:`Outcome.stdout` and :attr:`Outcome.stderr` hold their last ``tail``
characters, also when the child crashed or was killed, and the files are removed.

A daemonic process (a ``multiprocessing`` pool worker, a Dask worker started in daemon mode) may
not start children, so :func:`run_in_child` refuses it with :class:`~hierstl.errors.IsolationError`
unless the caller asks for ``inline_when_daemonic=True``. The call then runs *in this process*,
with weaker isolation: a crash takes the caller with it, ``memory_limit`` and ``backstop`` do not
apply, and the time limit is checked when the call returns, since code running in this
process cannot be stopped safely part-way (an asynchronous exception could leave a solver's
state broken): a call that returns late is a ``"timeout"`` and its value is dropped, a call that
hangs hangs the caller. :attr:`Outcome.in_child` says which of the two ran.

This module is at the bottom of the layers: it imports nothing of hierstl but
:mod:`hierstl.errors` and :mod:`hierstl._validation`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import multiprocessing
import os
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from hierstl._validation import number_at_least
from hierstl.errors import IsolationError

__all__ = ["MAX_TIMEOUT", "Outcome", "Status", "check_timeout", "describe_exception",
           "die_with_parent", "exit_text", "run_in_child"]

#: The longest time limit (seconds) a child can be given: the operating system's timers and
#: ``poll`` take milliseconds in a signed 32-bit integer (2**31 ms is about 24.8 days).
MAX_TIMEOUT = (2**31 - 1) / 1000.0 - 3600.0

Status = Literal["ok", "error", "crashed", "timeout", "cancelled"]

StartMethod = Literal["fork", "forkserver", "spawn"]


@dataclass(frozen=True)
class Outcome:
    """What became of a call in a child process.

    Attributes
    ----------
    status : {"ok", "error", "crashed", "timeout", "cancelled"}
        Module docstring.
    value : object
        The function's return value (``None`` unless ``status == "ok"``).
    message : str
        Empty for ``"ok"``; else why, in one line.
    seconds : float
        Wall time from the child's start to its result (or to the kill).
    exitcode : int or None
        The child's exit code (negative: the signal that ended it); ``None`` for a call run in
        this process.
    in_child : bool
        ``False`` when the call ran in this process (``inline_when_daemonic``, module
        docstring).
    stdout, stderr : str
        The last characters the child printed (``capture=True``; else empty).
    """

    status: Status
    value: Any = None
    message: str = ""
    seconds: float = float("nan")
    exitcode: int | None = None
    in_child: bool = True
    stdout: str = ""
    stderr: str = ""

    @property
    def ok(self) -> bool:
        """Whether the function returned."""
        return self.status == "ok"


def describe_exception(exc: BaseException) -> str:
    """``Type: message (at file:line in function)`` of the innermost frame, on one line.

    Parameters
    ----------
    exc : BaseException
        A caught exception (with its traceback).

    Returns
    -------
    str
    """
    frames = traceback.extract_tb(exc.__traceback__)
    where = ""
    if frames:
        last = frames[-1]
        where = f" (at {Path(last.filename).name}:{last.lineno} in {last.name})"
    try:
        text = " ".join(str(exc).split())
    except Exception:  # an exception whose __str__ fails still gets named
        text = "<its message cannot be printed>"
    return f"{type(exc).__name__}: {text}{where}"


def exit_text(code: int | None) -> str:
    """How a process ended, from its exit code: ``"was killed by SIGSEGV"``, ``"exited with
    status 3"`` or ``"did not exit"``.

    Parameters
    ----------
    code : int or None
        ``multiprocessing.Process.exitcode``.

    Returns
    -------
    str
    """
    if code is None:
        return "did not exit"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"was killed by {name}"
    return f"exited with status {code}"


def _cap_memory(limit: int) -> None:  # pragma: no cover - runs in the child
    try:
        import resource
    except ImportError:  # not on POSIX
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))


def die_with_parent() -> bool:
    """Have this process killed (SIGKILL) when its parent dies: ``prctl(PR_SET_PDEATHSIG)``
    on Linux; nothing elsewhere.

    Every child of :func:`run_in_child` calls it. A forkserver should call it too (from a
    module it preloads): its children keep it alive otherwise (each holds its "alive" pipe),
    after the process that started it has died. The parent is the *thread* that started the
    process, so call it only where that thread lives as long as the process should.

    Returns
    -------
    bool
        Whether the request was made (False: not Linux, or no ``prctl``).
    """
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    parent = os.getppid()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # no prctl: the backstop alarm still applies
        return False
    if os.getppid() != parent:  # pragma: no cover - the parent died before the request
        os._exit(1)
    return True


def _redirect(paths: tuple[str, str] | None) -> None:  # pragma: no cover - runs in the child
    """File descriptors 1 and 2 onto the capture files."""
    if paths is None:
        return
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()
    for fd, path in zip((1, 2), paths, strict=True):
        target = os.open(path, os.O_WRONLY | os.O_TRUNC)
        os.dup2(target, fd)
        os.close(target)
    # Python's own streams onto those descriptors too (a forked child may have inherited
    # streams that write elsewhere, e.g. a test runner's capture)
    sys.stdout = open(1, "w", encoding="utf-8", errors="backslashreplace", closefd=False)
    sys.stderr = open(2, "w", encoding="utf-8", errors="backslashreplace", closefd=False)


def _child(conn: Any, function: Callable[..., Any], args: Sequence[Any],
           kwargs: Mapping[str, Any], lifetime: int, memory_limit: int | None,
           capture: tuple[str, str] | None = None) -> None:  # pragma: no cover - in the child
    """The child: sends ``("ok", value)`` or ``("error", text)``; ends itself after
    ``lifetime`` seconds or when its parent dies."""
    die_with_parent()
    _redirect(capture)
    if hasattr(signal, "alarm"):
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.alarm(lifetime)
    try:
        try:
            if memory_limit is not None:
                _cap_memory(memory_limit)
            reply: tuple[str, Any] = ("ok", function(*args, **kwargs))
        except BaseException as exc:  # report every failure to the parent as text
            reply = ("error", describe_exception(exc))
        try:
            conn.send(reply)
        except Exception as exc:  # e.g. a return value that cannot be pickled
            conn.send(("error", f"the result could not be sent back: {describe_exception(exc)}"))
    finally:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                try:
                    stream.flush()
                except Exception:  # a stream the function closed or broke
                    pass
        conn.close()


def _context(start_method: StartMethod, preload: Sequence[str]) -> Any:
    methods = multiprocessing.get_all_start_methods()
    if start_method not in methods:  # pragma: no cover - Windows has spawn only
        start_method = "spawn"
    ctx = multiprocessing.get_context(start_method)
    if start_method == "forkserver" and preload:
        ctx.set_forkserver_preload(list(preload))
    return ctx


def check_timeout(timeout: Any, name: str = "timeout") -> float:
    """``timeout`` as seconds, refused unless a finite number in (0, :data:`MAX_TIMEOUT`]
    (:func:`hierstl._validation.number_at_least` and the operating system's upper limit).

    Parameters
    ----------
    timeout : object
        What the caller gave.
    name : str
        The argument's name in the message.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        Not a number, not finite, ≤ 0 or above :data:`MAX_TIMEOUT`.
    """
    what = f"argument {name}"
    limits = (f" (seconds in (0, {MAX_TIMEOUT:.0f}]: the operating system's timers stop at "
              "2**31 ms)")
    try:
        seconds = number_at_least(timeout, what, 0.0, strict=True)
    except (TypeError, ValueError) as exc:  # not a number is a bad value too, here
        raise ValueError(f"{exc}{limits}") from None
    if seconds > MAX_TIMEOUT:
        raise ValueError(f"{what}: expected a number of seconds <= {MAX_TIMEOUT:.0f}, got "
                         f"{timeout!r}{limits}")
    return seconds


def run_in_child(function: Callable[..., Any], args: Sequence[Any] = (),
                 kwargs: Mapping[str, Any] | None = None, *, timeout: float,
                 start_method: StartMethod = "forkserver", preload: Sequence[str] = (),
                 memory_limit: int | None = None, backstop: float = 10.0,
                 name: str = "hierstl-child", inline_when_daemonic: bool = False,
                 capture: bool = False, tail: int = 4000,
                 cancelled: Callable[[], bool] | None = None) -> Outcome:
    """Call ``function(*args, **kwargs)`` in a child process, waiting at most ``timeout`` s.

    Parameters
    ----------
    function : callable
        What to call. With ``"forkserver"`` or ``"spawn"`` it and its arguments are pickled
        (a module-level function); with ``"fork"`` anything goes, but forking a process that
        runs threads (e.g. a Dask worker) can deadlock the child.
    args : sequence
        Positional arguments.
    kwargs : Mapping, optional
        Keyword arguments.
    timeout : float
        Seconds to wait for the result (finite, at most :data:`MAX_TIMEOUT`).
    start_method : {"forkserver", "fork", "spawn"}
        How the child is started (``multiprocessing``'s start methods; spawn where the one
        asked for does not exist).
    preload : sequence of str
        Modules the forkserver imports once (``"forkserver"`` only; set for the whole
        process's forkserver, which starts on first use).
    memory_limit : int, optional
        Address-space cap of the child in bytes (``RLIMIT_AS``): a runaway allocation then
        fails with ``MemoryError`` in the child (status ``"error"``) instead of waking the
        kernel's out-of-memory killer.
    backstop : float
        Seconds past ``timeout`` after which the child ends itself (module docstring).
    name : str
        The child's process name.
    inline_when_daemonic : bool
        In a daemonic process, run the call in this process instead of refusing it: weaker
        isolation, the time limit checked when the call returns (module docstring).
    capture : bool
        Send the child's standard output and error to temporary files, not to this process's
        streams (module docstring); not for a call run inline.
    tail : int
        Characters of each stream kept in the outcome (the last ones).
    cancelled : callable, optional
        Asked about once a second while the child runs; True stops it (``"cancelled"``).

    Returns
    -------
    Outcome
        Never raises for what the function does (module docstring; inline, a
        ``BaseException`` that is not an ``Exception``, such as ``KeyboardInterrupt``,
        propagates).

    Raises
    ------
    IsolationError
        This process is daemonic (Python does not let daemonic processes have children) and
        ``inline_when_daemonic`` is false.
    ValueError
        A timeout that is not a finite number in (0, :data:`MAX_TIMEOUT`].
    """
    timeout = check_timeout(timeout)
    if multiprocessing.current_process().daemon:
        return _in_daemon(function, args, kwargs or {}, timeout, inline_when_daemonic)
    ctx = _context(start_method, preload)
    receive, send = ctx.Pipe(duplex=False)
    files = _capture_files() if capture else None
    process = ctx.Process(target=_child, name=name, args=(
        send, function, tuple(args), dict(kwargs or {}),
        min(math.ceil(timeout + backstop), int(MAX_TIMEOUT)), memory_limit, files))
    try:
        outcome = _start_and_wait(process, receive, send, timeout, cancelled)
        if files is None:
            return outcome
        stdout, stderr = (_tail(path, tail) for path in files)
        return dataclasses.replace(outcome, stdout=stdout, stderr=stderr)
    finally:
        for path in files or ():
            with contextlib.suppress(OSError):
                os.unlink(path)


def _start_and_wait(process: Any, receive: Any, send: Any, timeout: float,
                    cancelled: Callable[[], bool] | None) -> Outcome:
    """Start the child and wait for its outcome; it is gone when this returns."""
    start = time.perf_counter()
    process.start()
    send.close()
    try:
        return _wait(process, receive, timeout, start, cancelled)
    finally:
        receive.close()
        if process.is_alive():  # a child that hangs after sending, or an interrupted wait
            process.kill()
        process.join()


def _capture_files() -> tuple[str, str]:
    paths = []
    for stream in ("stdout", "stderr"):
        fd, path = tempfile.mkstemp(prefix=f"hierstl-{stream}-", suffix=".txt")
        os.close(fd)
        paths.append(path)
    return paths[0], paths[1]


def _tail(path: str, characters: int) -> str:
    """The last ``characters`` of a capture file (read from its end: the file may be huge)."""
    with open(path, "rb") as handle:
        size = handle.seek(0, os.SEEK_END)
        handle.seek(max(0, size - 4 * characters))
        text = handle.read().decode("utf-8", errors="replace")
    if len(text) <= characters and size <= 4 * characters:
        return text
    return f"[... {size} bytes in all, the last {characters} characters:]\n{text[-characters:]}"


def _in_daemon(function: Callable[..., Any], args: Sequence[Any], kwargs: Mapping[str, Any],
               timeout: float, inline: bool) -> Outcome:
    """A call from a daemonic process: inline if asked, else refused."""
    if inline:
        return _run_inline(function, args, kwargs, timeout)
    raise IsolationError("this process is daemonic, and Python does not allow a daemonic "
                         "process to start the child process (inline_when_daemonic=True "
                         "runs the call in this process, with weaker isolation)")


def _run_inline(function: Callable[..., Any], args: Sequence[Any], kwargs: Mapping[str, Any],
                timeout: float) -> Outcome:
    """``function(*args, **kwargs)`` in this process, the time limit checked on return."""
    start = time.perf_counter()
    try:
        value = function(*args, **kwargs)
    except Exception as exc:  # reported as in a child; KeyboardInterrupt & co. propagate
        return Outcome("error", None, describe_exception(exc), time.perf_counter() - start,
                       None, in_child=False)
    seconds = time.perf_counter() - start
    if seconds > timeout:
        return Outcome("timeout", None, f"exceeded the time limit of {timeout:g} s (took "
                       f"{seconds:.3g} s in this daemonic process, where it could not be "
                       "stopped earlier)", seconds, None, in_child=False)
    return Outcome("ok", value, "", seconds, None, in_child=False)


def _poll(receive: Any, timeout: float, start: float,
          cancelled: Callable[[], bool] | None) -> Status | None:
    """Wait for the child's reply: None when it came, else why not."""
    if cancelled is None:
        return None if receive.poll(timeout) else "timeout"
    while True:
        left = timeout - (time.perf_counter() - start)
        if left <= 0:
            return "timeout"
        if receive.poll(min(left, 1.0)):
            return None
        if cancelled():
            return "cancelled"


def _wait(process: Any, receive: Any, timeout: float, start: float,
          cancelled: Callable[[], bool] | None = None) -> Outcome:
    """The outcome of a started child: its reply, its death, the time limit or the caller's
    cancellation."""
    stopped = _poll(receive, timeout, start, cancelled)
    if stopped is not None:
        process.kill()
        process.join()
        why = (f"exceeded the time limit of {timeout:g} s" if stopped == "timeout" else
               "was cancelled by the caller")
        return Outcome(stopped, None, f"{why}; its process was killed",
                       time.perf_counter() - start, process.exitcode)
    try:
        kind, payload = receive.recv()
    except EOFError:  # the child ended without a result
        process.join()
        return Outcome("crashed", None, f"the process {exit_text(process.exitcode)} before "
                       "returning a result", time.perf_counter() - start, process.exitcode)
    seconds = time.perf_counter() - start
    process.join(timeout=5.0)
    if kind == "ok":
        return Outcome("ok", payload, "", seconds, process.exitcode)
    return Outcome("error", None, payload, seconds, process.exitcode)
