"""Job kinds: a name resolved to a function that turns a job's parameters into one table row.

A job is a kind name plus a plain dict of parameters (:class:`hierstl.campaign.grid.Job`). The
kind says which function runs it and which parameters it accepts (the function's signature: a
grid key that is not a parameter is refused by name before anything runs). The function returns
a dict of scalars, one table row; a ``status`` and ``message`` in it are the job's (default
``"ok"``), and columns named ``*_seconds`` are wall-clock times (left out when two runs of a
campaign are compared).

Built-in kinds
--------------
``closed_loop``
    Algorithm 2 in closed loop on one of the library's scenarios (``section5``, ``example41``,
    ``double_integrator``, ``unicycle``): one abstract run and ``n_runs`` disturbed concrete
    realizations drawn with ``seed``.
``stlpy``
    ``hierstl.interop.stlpy.run_scenario(**parameters).row()``: an stlpy benchmark scenario
    through the hierarchy or one of the peers (``backend``). Its parameters are those of
    ``run_scenario``.
``probe``
    A job that returns, sleeps, raises, crashes the process or hangs on request: checks that a
    cluster isolates failures before a long campaign is sent to it.

A function outside the registry can be named directly as ``"package.module:function"``; its
signature is its parameter list. Naming one runs arbitrary code (``"os:system"`` would run a
shell command): a grid is as trusted as code, and :func:`hierstl.campaign.grid.parse_grid`
refuses such a kind unless imports are allowed (``--allow-imported-kinds``).
"""

from __future__ import annotations

import importlib
import inspect
import os
import time
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

__all__ = ["CLOSED_LOOP_SCENARIOS", "JOB_KINDS", "PROBE_ACTIONS", "JobKind",
           "check_closed_loop_job", "check_probe_job", "check_stlpy_job",
           "closed_loop_job", "job_kind", "probe_job", "scalar", "stlpy_job"]


@dataclass(frozen=True)
class JobKind:
    """One kind of job.

    Attributes
    ----------
    name : str
        The name grids use (``[campaign] kind = ...``).
    target : str
        ``"module:function"`` of the function that runs a job; imported only when needed (the
        kind's dependencies, e.g. stlpy, are not imported to read a grid of another kind).
    signature_of : str
        ``"module:function"`` whose signature lists the accepted parameters (default: target).
    description : str
        One line for listings and error messages.
    check : str
        ``"module:function"`` called with each job's parameters when the grid is read; raises
        ValueError naming the parameter for a job that cannot run (default: none). For kinds
        whose signature ends in ``**options``, where names alone cannot be checked.
    """

    name: str
    target: str
    signature_of: str = ""
    description: str = ""
    check: str = ""

    def check_job(self, params: Mapping[str, Any]) -> None:
        """Run the kind's :attr:`check` on one job's parameters (nothing without one).

        Parameters
        ----------
        params : Mapping of str to object
            The job's parameters by name.

        Raises
        ------
        ValueError
            The job cannot run; the message names the parameter.
        ImportError
            The kind's check function cannot be imported (names the kind and the function).
        """
        if self.check:
            _import(self.check, f"job kind {self.name!r}")(params)

    def function(self) -> Callable[..., Mapping[str, Any]]:
        """The function that runs one job (imported on first use).

        Raises
        ------
        ImportError
            The module of the kind cannot be imported or does not define the function; the
            message names the kind and the missing name.
        """
        return _import(self.target, f"job kind {self.name!r}")

    def parameters(self) -> dict[str, inspect.Parameter]:
        """Accepted parameters by name, in signature order (``**kwargs`` excluded).

        Raises
        ------
        ImportError
            As :meth:`function`.
        """
        fn = _import(self.signature_of or self.target, f"job kind {self.name!r}")
        return {name: p for name, p in inspect.signature(fn).parameters.items()
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}

    def accepts_any_keyword(self) -> bool:
        """Whether the signature ends in ``**kwargs`` (then unknown keys cannot be refused)."""
        fn = _import(self.signature_of or self.target, f"job kind {self.name!r}")
        return any(p.kind is p.VAR_KEYWORD for p in inspect.signature(fn).parameters.values())

    def type_hints(self) -> dict[str, Any]:
        """Resolved annotations of the parameters ({} where they cannot be resolved)."""
        fn = _import(self.signature_of or self.target, f"job kind {self.name!r}")
        try:
            return typing.get_type_hints(fn)
        except Exception:  # annotations that do not resolve: names are still checked
            return {}

    @staticmethod
    def is_timing(column: str) -> bool:
        """Whether a result column is a wall-clock time (``*_seconds``).

        Parameters
        ----------
        column : str
            Name of a result column.

        Returns
        -------
        bool
        """
        return column.endswith("_seconds")


def _import(target: str, purpose: str) -> Any:
    module, _, attr = target.partition(":")
    if not module or not attr:
        raise ImportError(f"{purpose}: {target!r} is not of the form 'package.module:function'")
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"{purpose} needs `{module}.{attr}`, but `{module}` cannot be "
                          f"imported ({exc})") from exc
    try:
        return getattr(mod, attr)
    except AttributeError:
        raise ImportError(f"{purpose} needs `{module}.{attr}`, which `{module}` does not "
                          "define") from None


# ---------------------------------------------------------------------------------------------
# built-in kinds
# ---------------------------------------------------------------------------------------------

#: Scenarios of the ``closed_loop`` kind: name → factory in :mod:`hierstl.examples`.
CLOSED_LOOP_SCENARIOS = {
    "section5": "hierstl.examples:section5",
    "example41": "hierstl.examples:example41",
    "double_integrator": "hierstl.examples.double_integrator:double_integrator_scenario",
    "unicycle": "hierstl.examples:unicycle_scenario",
}


ClosedLoopScenario = Literal["section5", "example41", "double_integrator", "unicycle"]


#: Scenarios of the ``closed_loop`` kind whose abstraction's speed (U′ = [−s, s]²) is a parameter.
SPEED_SCENARIOS = ("double_integrator", "unicycle")


def closed_loop_job(scenario: ClosedLoopScenario, seed: int = 0, n_runs: int = 100,
                    disturbances: Literal["uniform", "extreme"] = "uniform",
                    speed: float | None = None) -> dict[str, Any]:
    """Algorithm 2 in closed loop on a scenario of :mod:`hierstl.examples`: one row.

    Parameters
    ----------
    scenario : {"section5", "example41", "double_integrator", "unicycle"}
        The scenario (its own ε, formula, initial state and choice rule).
    seed : int
        Seed of the disturbance draws.
    n_runs : int
        Number of disturbed concrete realizations.
    disturbances : {"uniform", "extreme"}
        Draw w uniformly from W or from its vertices.
    speed : float, optional
        Half-width s of U′ = [−s, s]² for ``double_integrator`` and ``unicycle`` (default:
        the scenario's): the paper's trade-off, a smaller U′ gives a smaller certified ε but a
        slower abstract motion.

    Returns
    -------
    dict
        ``status`` ``"infeasible"`` with the library's explanation as ``message`` when z₀ is
        outside the satisfiable set of φ^ε (then no run is made); ``eps``; ``success`` (every
        realization satisfies φ), ``success_rate`` (fraction of
        realizations with ρ^φ(y) ≥ 0), ``worst_robustness``, ``abstract_robustness`` (ρ^{φ^ε}(q)),
        ``max_error`` (max_k ‖y_k − q_k‖ over realizations), ``precision_kept``,
        ``inputs_admissible``; ``construct_seconds`` (scenario + Algorithm 1),
        ``online_seconds`` (the closed loop), ``total_seconds``.

    Raises
    ------
    ValueError
        Unknown scenario or disturbance mode, ``n_runs`` < 1, a speed for a scenario without
        one, or a speed the scenario cannot certify.
    """
    _check_closed_loop(scenario, n_runs, disturbances, speed)
    from hierstl.errors import NotSatisfiableError

    start = time.perf_counter()
    factory = _import(CLOSED_LOOP_SCENARIOS[scenario], f"scenario {scenario!r}")
    built = factory() if speed is None else factory(speed=speed)
    base = getattr(built, "scenario", built)  # a ScenarioWithInitialState wraps its Scenario
    try:
        controller = base.controller()
        constructed = time.perf_counter()
        result = built.run(n_runs=n_runs, disturbances=disturbances, seed=seed,
                           controller=controller)
    except NotSatisfiableError as exc:  # a result of the design (e.g. U' too small), not a crash
        return _infeasible_row(exc, float(base.eps), time.perf_counter() - start)
    done = time.perf_counter()
    rho = result.concrete.rho
    return {
        "eps": float(result.eps),
        "success": bool(result.all_satisfied),
        "success_rate": float((rho >= 0).mean()),
        "worst_robustness": float(rho.min()),
        "abstract_robustness": float(result.abstract.rho_eps),
        "max_error": float(result.concrete.max_error.max()),
        "precision_kept": bool(result.precision_kept),
        "inputs_admissible": bool(result.inputs_admissible),
        "construct_seconds": constructed - start,
        "online_seconds": done - constructed,
        "total_seconds": done - start,
    }


def _check_closed_loop(scenario: str, n_runs: int, disturbances: str,
                       speed: float | None) -> None:
    if scenario not in CLOSED_LOOP_SCENARIOS:
        raise ValueError(f"parameter scenario: expected one of {sorted(CLOSED_LOOP_SCENARIOS)}, "
                         f"got {scenario!r}")
    if disturbances not in ("uniform", "extreme"):
        raise ValueError("parameter disturbances: expected 'uniform' or 'extreme', got "
                         f"{disturbances!r}")
    if n_runs < 1:
        raise ValueError(f"parameter n_runs: expected an integer >= 1, got {n_runs}")
    if speed is not None and scenario not in SPEED_SCENARIOS:
        raise ValueError(f"parameter speed: the scenario {scenario!r} has the paper's fixed U'; "
                         f"speed is a parameter of {', '.join(SPEED_SCENARIOS)} only")
    if speed is not None and not 0 < speed < float("inf"):
        raise ValueError(f"parameter speed: expected a finite number > 0, got {speed}")


def check_closed_loop_job(params: Mapping[str, Any]) -> None:
    """Refuse a ``closed_loop`` job before it runs: what :func:`closed_loop_job` would refuse
    (an unknown scenario or disturbance mode, ``n_runs`` < 1, a speed that is not a positive
    number or for a scenario without one).

    Parameters
    ----------
    params : Mapping
        The job's parameters.

    Raises
    ------
    ValueError
        Naming the parameter.
    """
    _check_closed_loop(params.get("scenario", ""), params.get("n_runs", 100),
                       params.get("disturbances", "uniform"), params.get("speed"))


def _infeasible_row(exc: Exception, eps: float, seconds: float) -> dict[str, Any]:
    """The row of a design whose z₀ is outside the satisfiable set: no run was made."""
    nan = float("nan")
    return {"status": "infeasible", "message": str(exc), "eps": eps, "success": False,
            "success_rate": 0.0, "worst_robustness": nan, "abstract_robustness": nan,
            "max_error": nan, "precision_kept": None, "inputs_admissible": None,
            "construct_seconds": seconds, "online_seconds": nan, "total_seconds": seconds}


def stlpy_job(**parameters: Any) -> dict[str, Any]:
    """``hierstl.interop.stlpy.run_scenario(**parameters).row()`` (the ``stlpy`` kind).

    Parameters
    ----------
    **parameters
        Those of ``run_scenario`` (scenario, backend, n_runs, seed, w_bar, ...).

    Returns
    -------
    dict
        The result's row: scenario, backend, seed, w_bar, eps, n_runs, success, success_rate,
        worst_robustness, construct_seconds, online_seconds, total_seconds, status, message.

    Raises
    ------
    ImportError
        ``hierstl.interop.stlpy`` is not available.
    """
    run_scenario = _import("hierstl.interop.stlpy:run_scenario", "job kind 'stlpy'")
    return dict(run_scenario(**parameters).row())


#: Options of the ``stlpy`` kind checked before a job runs: name → (test, what it must be).
_STLPY_OPTION_CHECKS: dict[str, tuple[Callable[[Any], bool], str]] = {
    "disturbances": (lambda v: v in ("uniform", "extreme"), "'uniform' or 'extreme'"),
    "T": (lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 1,
          "an integer >= 1"),
    **{name: (lambda v: _is_number(v) and 0 < v < float("inf"), "a finite number of seconds > 0")
       for name in ("milp_time_limit", "direct_cap", "gradient_cap")},
}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_stlpy_job(params: Mapping[str, Any]) -> None:
    """Refuse an ``stlpy`` job before it runs: an unknown scenario or backend (the public
    ``SCENARIOS`` and ``BACKENDS`` of :mod:`hierstl.interop.stlpy`), a key that is neither a
    parameter of ``run_scenario`` nor one of its ``OPTIONS``, or a bad value of an option
    (``disturbances``, ``T``, ``milp_time_limit``, ``direct_cap``, ``gradient_cap``), each
    named as such.

    Parameters
    ----------
    params : Mapping
        The job's parameters.

    Raises
    ------
    ValueError
        Naming the parameter and the known values.
    """
    module = importlib.import_module("hierstl.interop.stlpy")
    for name, known in (("scenario", module.SCENARIOS), ("backend", module.BACKENDS)):
        if name in params and params[name] not in known:
            raise ValueError(f"{name}: expected one of {', '.join(map(repr, known))}, got "
                             f"{params[name]!r}")
    options = module.OPTIONS
    named = set(inspect.signature(module.run_scenario).parameters)
    unknown = sorted(set(params) - named - set(options))
    if unknown:
        raise ValueError(f"unknown key {unknown[0]!r}: not a parameter of run_scenario "
                         f"(parameters and options: {', '.join(sorted(named - {'options'}))}"
                         f", {', '.join(sorted(options))})")
    for name, (test, expected) in _STLPY_OPTION_CHECKS.items():
        if name in params and not test(params[name]):
            raise ValueError(f"option {name}: expected {expected}, got {params[name]!r}")


#: What the ``probe`` kind can be asked to do.
ProbeAction = Literal["return", "sleep", "raise", "exit", "crash", "hang", "allocate", "print",
                      "large", "huge"]
PROBE_ACTIONS: tuple[str, ...] = typing.get_args(ProbeAction)


def probe_job(action: ProbeAction = "return", value: float = 0.0,
              seconds: float = 0.0) -> dict[str, Any]:
    """A job that misbehaves on request, to check a cluster's isolation (the ``probe`` kind).

    Parameters
    ----------
    action : {"return", "sleep", "raise", "exit", "crash", "hang", "allocate", "print", \
"large", "huge"}
        ``return`` the value; ``sleep`` for ``seconds`` and return it; ``raise`` a RuntimeError;
        ``exit`` the process with status 3 (no result); ``crash`` the process with a
        segmentation fault; ``hang`` forever (until the time limit kills it); ``allocate``
        ``value`` MiB and hold them; ``print`` ``value`` lines on stdout and on stderr;
        return a ``large`` string of ``value`` MiB (column ``blob``); return a ``huge``
        integer, 2**70 + value (column ``big``), and a column ``mixed`` that is an integer for
        an even value and a string for an odd one.
    value : float
        Echoed in the row (``value`` and ``value_squared``).
    seconds : float
        Sleep time of ``sleep``.

    Returns
    -------
    dict
        ``value``, ``value_squared``, ``slept_seconds``.

    Raises
    ------
    RuntimeError
        For ``action = "raise"``.
    ValueError
        Unknown action.
    """
    if action not in PROBE_ACTIONS:
        raise ValueError(f"parameter action: expected one of {PROBE_ACTIONS}, got {action!r}")
    slept = 0.0
    if action == "sleep":
        start = time.perf_counter()
        time.sleep(seconds)
        slept = time.perf_counter() - start
    elif action == "raise":
        raise RuntimeError(f"probe asked to raise (value={value:g})")
    elif action == "exit":
        os._exit(3)
    elif action == "crash":
        import ctypes

        ctypes.string_at(0)  # reads address 0: SIGSEGV
    elif action == "hang":
        while True:
            time.sleep(1.0)
    row: dict[str, Any] = {"value": value, "value_squared": value * value,
                           "slept_seconds": slept}
    return {**row, **_probe_extra(action, value)}


def _probe_extra(action: str, value: float) -> dict[str, Any]:
    """The columns and side effects of the probe's resource actions."""
    if action == "allocate":
        held = bytearray(int(value * 2**20))
        held[::4096] = b"x" * len(held[::4096])  # touch every page
        return {"allocated_bytes": len(held)}
    if action == "print":
        import sys

        for i in range(int(value)):
            print(f"stdout line {i}")
            print(f"stderr line {i}", file=sys.stderr)
        return {}
    if action == "large":
        return {"blob": "x" * int(value * 2**20)}
    if action == "huge":
        number = int(value)
        return {"big": 2**70 + number, "mixed": number if number % 2 == 0 else str(number)}
    return {}


def check_probe_job(params: Mapping[str, Any]) -> None:
    """Refuse a ``probe`` job before it runs: an unknown action, a negative or infinite sleep,
    a value that is not finite.

    Parameters
    ----------
    params : Mapping
        The job's parameters.

    Raises
    ------
    ValueError
        Naming the parameter.
    """
    action = params.get("action", "return")
    if action not in PROBE_ACTIONS:
        raise ValueError(f"parameter action: expected one of {PROBE_ACTIONS}, got {action!r}")
    seconds, value = params.get("seconds", 0.0), params.get("value", 0.0)
    if not 0 <= seconds < float("inf"):
        raise ValueError(f"parameter seconds: expected a finite number >= 0, got {seconds}")
    if not abs(value) < float("inf"):
        raise ValueError(f"parameter value: expected a finite number, got {value}")


#: The registry: kind name → :class:`JobKind`.
JOB_KINDS: dict[str, JobKind] = {
    kind.name: kind
    for kind in (
        JobKind("closed_loop", "hierstl.campaign.kinds:closed_loop_job",
                check="hierstl.campaign.kinds:check_closed_loop_job",
                description="Algorithm 2 on a scenario of hierstl.examples"),
        JobKind("stlpy", "hierstl.campaign.kinds:stlpy_job",
                signature_of="hierstl.interop.stlpy:run_scenario",
                check="hierstl.campaign.kinds:check_stlpy_job",
                description="an stlpy benchmark scenario (hierstl.interop.stlpy.run_scenario)"),
        JobKind("probe", "hierstl.campaign.kinds:probe_job",
                check="hierstl.campaign.kinds:check_probe_job",
                description="returns, sleeps, raises, exits, crashes, hangs, allocates, "
                            "prints or returns large values on request"),
    )
}


def job_kind(name: str) -> JobKind:
    """The kind called ``name``: a registered one, or ``"package.module:function"``.

    Parameters
    ----------
    name : str
        A key of :data:`JOB_KINDS` or an import path with a colon.

    Returns
    -------
    JobKind

    Raises
    ------
    KeyError
        Neither a registered kind nor an import path; the message lists the registered kinds.
    """
    if name in JOB_KINDS:
        return JOB_KINDS[name]
    if ":" in name:
        return JobKind(name, name, description=f"the function {name}")
    raise KeyError(f"unknown job kind {name!r}: expected one of {sorted(JOB_KINDS)} or "
                   "'package.module:function'")


def scalar(column: str, value: Any) -> Any:
    """``value`` as a plain Python scalar for the table (NumPy scalars unwrapped).

    Parameters
    ----------
    column : str
        The column's name (for the error message).
    value : Any
        What a kind returned for it.

    Returns
    -------
    None, bool, int, float or str

    Raises
    ------
    TypeError
        The value is not a scalar (None, bool, int, float, str); the message names the column.
    """
    if hasattr(value, "item") and getattr(value, "shape", None) == ():
        value = value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"column {column!r}: a row holds scalars (None, bool, int, float, str), "
                    f"got {type(value).__name__}")
