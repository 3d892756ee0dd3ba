"""hierstl.isolation: a call in a child process ends as ok, error, crashed or timeout, and the
child is gone when the call returns."""

import math
import multiprocessing
import os
import signal
import time
import types

import numpy as np
import pytest

from hierstl import isolation
from hierstl.errors import HierstlError, IsolationError
from hierstl.isolation import MAX_TIMEOUT, check_timeout, run_in_child


def _square(x):
    return x * x


def _raise():
    raise KeyError("nope")


def _exit():
    os._exit(3)


def _segfault():
    import ctypes

    ctypes.string_at(0)


def _hang():
    while True:
        time.sleep(0.1)


def _unpicklable():
    return lambda: None


def _allocate(n_bytes):
    return len(bytearray(n_bytes))


def _own_pid():
    return os.getpid()


@pytest.mark.parametrize("start_method", ["fork", "forkserver"])
def test_each_ending_is_named(start_method):
    ok = run_in_child(_square, (3,), timeout=30, start_method=start_method)
    assert (ok.status, ok.value, ok.message, ok.exitcode) == ("ok", 9, "", 0) and ok.ok
    error = run_in_child(_raise, timeout=30, start_method=start_method)
    assert error.status == "error" and not error.ok
    assert error.message.startswith("KeyError: 'nope' (at test_isolation.py:")
    assert "in _raise" in error.message
    exited = run_in_child(_exit, timeout=30, start_method=start_method)
    assert exited.status == "crashed" and "exited with status 3" in exited.message
    crashed = run_in_child(_segfault, timeout=30, start_method=start_method)
    assert crashed.status == "crashed" and "killed by SIGSEGV" in crashed.message
    assert crashed.exitcode == -signal.SIGSEGV


def test_a_hang_is_killed_at_the_time_limit_and_reaped():
    before = {p.pid for p in multiprocessing.active_children()}
    start = time.perf_counter()
    outcome = run_in_child(_hang, timeout=0.5, start_method="fork")
    assert outcome.status == "timeout" and "time limit of 0.5 s" in outcome.message
    assert 0.5 <= outcome.seconds < time.perf_counter() - start + 1e-9
    assert outcome.exitcode == -signal.SIGKILL
    assert {p.pid for p in multiprocessing.active_children()} <= before  # no child left


def test_a_result_that_cannot_be_sent_is_an_error():
    outcome = run_in_child(_unpicklable, timeout=30, start_method="fork")
    assert outcome.status == "error" and "could not be sent back" in outcome.message


def _address_space() -> int:
    """This process's current address space in bytes (what a forked child starts with)."""
    with open("/proc/self/status", encoding="ascii") as status:
        kib = next(int(line.split()[1]) for line in status if line.startswith("VmSize:"))
    return kib * 1024


def test_the_memory_limit_turns_a_runaway_allocation_into_an_error():
    # the cap counts the address space the child inherits, which depends on what the test
    # session has imported before: give the child 512 MiB above it
    headroom = 512 * 2**20
    limit = _address_space() + headroom
    outcome = run_in_child(_allocate, (2 * headroom,), timeout=30, start_method="fork",
                           memory_limit=limit)
    assert outcome.status == "error" and outcome.message.startswith("MemoryError")
    assert run_in_child(_allocate, (2**20,), timeout=30, start_method="fork",
                        memory_limit=limit).value == 2**20


def test_the_child_ends_itself_after_the_backstop():
    """The child's own SIGALRM: what ends it when the waiting parent was killed itself."""
    ctx = multiprocessing.get_context("spawn")
    receive, send = ctx.Pipe(duplex=False)
    process = ctx.Process(target=isolation._child, args=(send, _hang, (), {}, 1, None))
    process.start()
    send.close()
    process.join(timeout=30)
    assert not process.is_alive()
    assert process.exitcode == -signal.SIGALRM
    receive.close()


def test_a_daemonic_caller_is_refused(monkeypatch):
    monkeypatch.setattr(isolation.multiprocessing, "current_process",
                        lambda: types.SimpleNamespace(daemon=True))
    with pytest.raises(IsolationError, match="daemonic") as info:
        run_in_child(_square, (1,), timeout=1)
    assert isinstance(info.value, HierstlError) and isinstance(info.value, RuntimeError)
    assert "inline_when_daemonic" in str(info.value)


def _pretend_daemonic(monkeypatch):
    monkeypatch.setattr(isolation.multiprocessing, "current_process",
                        lambda: types.SimpleNamespace(daemon=True))


def _sleep_then_return(seconds, value):
    time.sleep(seconds)
    return value


def test_a_daemonic_caller_may_run_the_call_inline(monkeypatch):
    """``inline_when_daemonic``: the call runs in this process (its pid, a lambda that could not
    be pickled is fine), exceptions are reported as from a child, and ``in_child`` says so."""
    _pretend_daemonic(monkeypatch)
    ok = run_in_child(_own_pid, timeout=30, inline_when_daemonic=True)
    assert (ok.status, ok.value, ok.message, ok.exitcode, ok.in_child) == (
        "ok", os.getpid(), "", None, False)
    assert run_in_child(lambda x: x + 1, (1,), timeout=30, inline_when_daemonic=True).value == 2
    error = run_in_child(_raise, timeout=30, inline_when_daemonic=True)
    assert error.status == "error" and not error.in_child
    assert error.message.startswith("KeyError: 'nope' (at test_isolation.py:")
    kw = run_in_child(_sleep_then_return, kwargs={"seconds": 0, "value": "v"}, timeout=30,
                      inline_when_daemonic=True)
    assert kw.value == "v"


def test_an_inline_call_over_the_time_limit_is_a_timeout(monkeypatch):
    """Inline, the time limit is checked when the call returns: a late value is dropped."""
    _pretend_daemonic(monkeypatch)
    late = run_in_child(_sleep_then_return, (0.3, "late"), timeout=0.05,
                        inline_when_daemonic=True)
    assert (late.status, late.value, late.in_child) == ("timeout", None, False)
    assert late.seconds >= 0.3
    assert late.message.startswith("exceeded the time limit of 0.05 s")
    assert "daemonic" in late.message


def test_inline_is_only_for_daemonic_callers():
    """A caller that may have children gets a child even when inline is allowed."""
    outcome = run_in_child(_own_pid, timeout=30, start_method="fork", inline_when_daemonic=True)
    assert outcome.in_child and outcome.value != os.getpid()


@pytest.mark.parametrize("bad", [0, -1, math.inf, math.nan, 2**31 / 1000, "10", True, None])
def test_timeouts_the_timers_cannot_hold_are_refused(bad):
    with pytest.raises(ValueError, match="argument timeout"):
        check_timeout(bad)
    with pytest.raises(ValueError, match="argument timeout"):
        run_in_child(_square, (1,), timeout=bad)


def test_the_longest_timeout_is_accepted():
    assert check_timeout(MAX_TIMEOUT) == MAX_TIMEOUT
    assert check_timeout(np.int64(5)) == 5.0 and check_timeout(np.float32(0.5)) == 0.5
    assert run_in_child(_own_pid, timeout=MAX_TIMEOUT, start_method="fork").value != os.getpid()


class _Unprintable(Exception):
    def __str__(self):
        raise AttributeError("no message")


def _raise_unprintable():
    raise _Unprintable


def test_an_exception_that_cannot_be_printed_is_still_named():
    outcome = run_in_child(_raise_unprintable, timeout=30, start_method="fork")
    assert outcome.status == "error"
    assert outcome.message.startswith("_Unprintable: <its message cannot be printed>")


def _prints(n):
    import subprocess
    import sys

    for i in range(n):
        print(f"out {i}")
        print(f"err {i}", file=sys.stderr)
    sys.stdout.flush()
    os.write(1, b"raw fd 1\n")  # what compiled code writes
    subprocess.run(["echo", "from a grandchild"], check=True)  # and the child's own children
    return n


def _prints_then_exits():
    print("last words", flush=True)
    os._exit(4)


@pytest.mark.parametrize("start_method", ["fork", "forkserver"])
def test_capture_keeps_the_childs_output_out_of_the_callers_streams(start_method, capfd):
    outcome = run_in_child(_prints, (3,), timeout=30, start_method=start_method, capture=True)
    assert outcome.ok and outcome.value == 3
    assert outcome.stdout == "out 0\nout 1\nout 2\nraw fd 1\nfrom a grandchild\n"
    assert outcome.stderr == "err 0\nerr 1\nerr 2\n"
    crashed = run_in_child(_prints_then_exits, timeout=30, start_method=start_method,
                           capture=True)
    assert crashed.status == "crashed" and crashed.stdout == "last words\n"
    captured = capfd.readouterr()
    assert "out 0" not in captured.out and "err 0" not in captured.err
    assert "last words" not in captured.out


def test_capture_keeps_a_bounded_tail():
    outcome = run_in_child(_prints, (20_000,), timeout=60, start_method="fork", capture=True,
                           tail=500)
    assert outcome.stdout.endswith("out 19999\nraw fd 1\nfrom a grandchild\n")
    assert "bytes in all" in outcome.stdout and len(outcome.stdout) < 600

def test_the_capture_files_are_removed(tmp_path, monkeypatch):
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr(isolation.tempfile, "tempdir", None)  # read TMPDIR again
    during = run_in_child(os.listdir, (str(tmp_path),), timeout=30, start_method="fork",
                          capture=True)
    assert sorted(name.split("-")[1] for name in during.value) == ["stderr", "stdout"]
    for function in (_prints_then_exits, _hang):
        run_in_child(function, timeout=1, start_method="fork", capture=True)
    assert list(tmp_path.iterdir()) == []


def test_a_cancelled_call_is_stopped_and_reaped():
    start = time.perf_counter()
    asked = []

    def cancelled():
        asked.append(time.perf_counter())
        return len(asked) >= 2

    outcome = run_in_child(_hang, timeout=60, start_method="fork", cancelled=cancelled)
    assert outcome.status == "cancelled" and "cancelled by the caller" in outcome.message
    assert time.perf_counter() - start < 30 and outcome.exitcode == -signal.SIGKILL


def _middle(path):
    """A process that runs a hanging child and tells its pid."""
    def tell():
        with open(path, "w") as handle:
            handle.write(str(os.getpid()))
        _hang()

    run_in_child(tell, timeout=300, start_method="fork")


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_child_dies_with_the_process_that_started_it(tmp_path):
    path = tmp_path / "pid"
    middle = multiprocessing.get_context("fork").Process(target=_middle, args=(str(path),))
    middle.start()
    deadline = time.monotonic() + 30
    while not (path.exists() and path.read_text()):
        assert time.monotonic() < deadline
        time.sleep(0.05)
    child = int(path.read_text())
    assert _alive(child)
    os.kill(middle.pid, signal.SIGKILL)  # the caller dies while waiting: no backstop for 300 s
    middle.join()
    deadline = time.monotonic() + 10
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child)
