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
