"""The command line: ``python -m hierstl {figures,run,check}``.

``figures``
    Recompute the paper's Section V closed loop (one abstract run, ``N`` concrete realizations)
    and Example 4.1, write Figs. 1–4 and the Example 4.1 figure as PNG and SVG, and the rerun
    recording ``section5.rrd``. This is ``make figures``.
``run``
    Simulate a scenario for ``N`` disturbance realizations and print a report: robustness of
    every realization, the largest output error against ε, input admissibility, event times.
``check``
    Print the checks of the robust approximate simulation relation (Definitions 3.1–3.3,
    Theorem 3.1) for a scenario of the paper, or the exact certificate of one of ours (with the
    general checker's report as a second opinion, not counted in the verdicts).

The command line only wires the library together: every number comes from
:mod:`hierstl.examples`, :mod:`hierstl.hierarchy` and :mod:`hierstl.relation`.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from hierstl import plotting
from hierstl.examples import (
    example41,
    example41_exact,
    example41_systems,
    section5,
    section5_systems,
)
from hierstl.examples.double_integrator import double_integrator_scenario
from hierstl.examples.example41 import PAPER_ABSTRACT, PAPER_CONCRETE
from hierstl.examples.unicycle import unicycle_scenario
from hierstl.recording import record_run
from hierstl.relation import NormSimulationFunction, Verdict, check_relation, check_theorem31
from hierstl.stl import Always, Eventually

__all__ = ["RunView", "build_parser", "main"]

DESCRIPTION = """\
hierstl reproduces, checks and extends P. Yu and D. V. Dimarogonas, "Hierarchical control for
uncertain discrete-time nonlinear systems under signal temporal logic specifications".

  python -m hierstl figures --figures figures --logs logs   # every figure + logs/section5.rrd
  python -m hierstl run --scenario section5 -n 100 --seed 0  # closed loop, printed report
  python -m hierstl check --scenario section5                # simulation-relation checks

`make figures` runs the first command; open the recording with `rerun logs/section5.rrd`.
"""

SCENARIOS = ("section5", "example41")
#: Scenarios of ``check``: the paper's two (Def. 3.3 and Theorem 3.1 checked directly) and ours
#: (their exact certificates, with the general checker as a second opinion).
CHECK_SCENARIOS = (*SCENARIOS, "double_integrator", "unicycle")
#: Scenarios of ``run``: the paper's two and ours beyond the paper (name → factory in
#: hierstl.examples).
RUN_SCENARIOS: dict[str, Callable[[], Any]] = {
    "section5": section5,
    "example41": example41,
    "double_integrator": double_integrator_scenario,
    "unicycle": unicycle_scenario,
}
#: The paper's systems (Σ, Σ′, u_v) per scenario of ``check``.
PAPER_SYSTEMS: dict[str, Callable[[], Any]] = {
    "section5": section5_systems,
    "example41": example41_systems,
}

#: |ρ| below this is reported as rounding of an exact zero (tubes are closed sets).
ROUNDING_TOL = 1e-9


class _Progress:
    """Numbered progress lines with elapsed time on a stream (stderr by default)."""

    def __init__(self, total: int, stream: TextIO, quiet: bool = False) -> None:
        self.total, self.stream, self.quiet = total, stream, quiet
        self.count = 0

    def __call__(self, label: str, fn: Callable[[], Any]) -> Any:
        self.count += 1
        if not self.quiet:
            print(f"[{self.count}/{self.total}] {label} ...", end="", file=self.stream,
                  flush=True)
        start = time.perf_counter()
        result = fn()
        if not self.quiet:
            print(f" {time.perf_counter() - start:.3f} s", file=self.stream, flush=True)
        return result


# --------------------------------------------------------------------------------------------
# adapters to the scenario layers (the only place that names them)
# --------------------------------------------------------------------------------------------


def _scenario(name: str) -> Any:
    return RUN_SCENARIOS[name]()


@dataclass(frozen=True, eq=False)
class RunView:
    """The arrays of one closed-loop result, in the shapes plotting and recording take.

    ``times (T,)``, ``q (T, n_y)``, ``y (B, T, n_y)``, ``u (B, T-1, n_u)``, ``v (T-1, n_v)``,
    ``errors (B, T)``, ``robustness (B,)`` (ρ^φ(y)), ``abstract_robustness`` (ρ^{φ^ε}(q)),
    ``inputs_admissible (B,)``, ``events`` (label → per-realization times, NaN = never),
    ``abstract_events`` (the online synthesizer's log), ``result`` (the library's object).

    Parameters
    ----------
    times, q, y, u, v, errors, robustness : numpy.ndarray
        As above.
    abstract_robustness : float
        ρ^{φ^ε}(q).
    inputs_admissible : numpy.ndarray
        Per realization.
    events : dict
        Label → per-realization times.
    abstract_events : tuple of str
        The online synthesizer's log.
    result : ClosedLoopResult
        The library's object.
    """

    times: np.ndarray
    q: np.ndarray
    y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    errors: np.ndarray
    robustness: np.ndarray
    abstract_robustness: float
    inputs_admissible: np.ndarray
    events: dict[str, np.ndarray]
    abstract_events: tuple[str, ...]
    result: Any


def _closed_loop(scenario: Any, n_realizations: int, seed: int, extreme: bool,
                 controller: Any = None) -> RunView:
    """``scenario.run`` (Algorithm 2: one abstract run, ``n_realizations`` concrete ones)."""
    result = scenario.run(n_runs=n_realizations, disturbances="extreme" if extreme else "uniform",
                          seed=seed, controller=controller)
    a, c = result.abstract, result.concrete
    events: dict[str, np.ndarray] = {}
    for name in c.enter:
        events[f"enter {name}"] = np.asarray(c.enter[name], float)
        events[f"leave {name}"] = np.asarray(c.leave[name], float)
    return RunView(np.asarray(a.times, float), np.asarray(a.q, float), np.asarray(c.y, float),
                   np.asarray(c.u, float), np.asarray(a.v, float), np.asarray(c.error, float),
                   np.asarray(c.rho, float), float(a.rho_eps), np.asarray(c.u_in_U, bool),
                   events, tuple(a.events), result)


def _task_windows(formula: Any) -> dict[str, tuple[float, float]]:
    """Time windows of the top-level ``F_[a,b] …`` tasks (``F_[a,b] G_[c,d]`` spans a+c…b+d)."""
    windows: dict[str, tuple[float, float]] = {}
    for task in getattr(formula, "children", (formula,)):
        if isinstance(task, Eventually) and np.isfinite(task.interval.b):
            a, b = float(task.interval.a), float(task.interval.b)
            inner = task.child
            if isinstance(inner, Always) and np.isfinite(inner.interval.b):
                a, b = a + float(inner.interval.a), b + float(inner.interval.b)
            windows[str(task)] = (a, b)
    return windows


def _active_tubes(view: RunView) -> tuple[list[Any], int]:
    """The active tube's set at each step k = 0…T (``AbstractRun.tube_sets``), for the recording.

    A set is kept only if it contains the abstract state ``z_k`` (a self-check); returns the list
    (``None`` where there is no set or the check failed) and the number of failed checks.
    """
    abstract = view.result.abstract
    z, labels = np.asarray(abstract.z, float), list(abstract.active)
    sets = list(getattr(abstract, "tube_sets", ()))
    tubes: list[Any] = []
    mismatches = 0
    for k in range(z.shape[0]):
        region = sets[k] if k < len(sets) else None
        if region is None or isinstance(region, str) or not hasattr(region, "contains"):
            tubes.append(None)
            continue
        if not bool(np.all(region.contains(z[k][None]))):
            mismatches += 1
            tubes.append(None)
            continue
        tubes.append({labels[min(k, len(labels) - 1)]: region})
    return tubes, mismatches


#: The paper's precision ε per scenario (Example 4.1: ε = 0.5; Section V: ε = 0.6).
PAPER_EPS = {"example41": 0.5, "section5": 0.6}


@dataclass(frozen=True)
class _Certified:
    """An example's own certificate shown as a report (text and verdict)."""

    text: str
    verdict: Any

    def __str__(self) -> str:
        return f"{self.text}\n  verdict: {self.verdict}"


def _certificate_reports(name: str) -> tuple[list[Any], list[Any]]:
    """(reports, second opinions) for the scenarios beyond the paper: the exact certificate of
    the example, and the general checker of Def. 3.3 (a counterexample search for the unicycle;
    for the double integrator it refutes the literal definition, whose ε-set leaves the velocity
    free — the certificate covers the reachable error set instead)."""
    scen = _scenario(name)
    sc = scen.scenario
    if name == "unicycle":
        cert = scen.certificate
        ok = cert.certified
        second = check_relation(sc.concrete, sc.abstract, sc.interface, sc.eps, disturbance="W")
    else:
        cert = scen.design.certificate
        ok = cert.admissible and cert.eps <= sc.eps
        second = check_relation(sc.concrete, sc.abstract, sc.interface, sc.eps)
    report = _Certified(f"{name}: {cert} (scenario eps = {sc.eps:g})",
                        Verdict.CERTIFIED if ok else Verdict.FALSIFIED)
    return [report], [second]


def _relation_reports(name: str) -> list[Any]:
    """Def. 3.3 checked directly; for Example 4.1 also Theorem 3.1 with the paper's constants
    (V = ‖x − z‖, α̲ = ᾱ = σ = identity, γ = 0.5). Section V states no such constants."""
    concrete, abstract, interface = PAPER_SYSTEMS[name]()
    eps = PAPER_EPS[name]
    reports = [check_relation(concrete, abstract, interface, eps)]
    if name == "example41":
        reports.append(check_theorem31(concrete, abstract, interface,
                                       NormSimulationFunction.identity(2),
                                       1.0, 1.0, 1.0, 0.5, eps))
    return reports


# --------------------------------------------------------------------------------------------
# commands
# --------------------------------------------------------------------------------------------


def _print_run_report(name: str, view: RunView, eps: float | None, out: TextIO) -> bool:
    """Print the per-realization report; return whether every realization met the guarantees."""
    rho, err, admissible = view.robustness, view.errors, view.inputs_admissible
    n = rho.size
    print(f"scenario {name}: {n} realizations, {err.shape[1]} samples "
          f"({view.times[0]:g}–{view.times[-1]:g} s)", file=out)
    rho_q = view.abstract_robustness
    note = ""
    if 0 > rho_q >= -ROUNDING_TOL:
        note = (" (zero up to floating-point rounding: q runs along the boundary of a tube, a "
                "closed set; the guarantee needs rho >= 0 of the exact trajectory)")
    elif rho_q < 0:
        note = " (NEGATIVE: the abstract run violates phi^eps; Theorem 4.2 does not apply)"
    print(f"  abstract run: robustness of phi^eps = {rho_q:.6g}{note}", file=out)
    print(f"  robustness of phi over realizations: min {rho.min():.6g}, "
          f"median {np.median(rho):.6g}, max {rho.max():.6g}; satisfied {int((rho >= 0).sum())}"
          f"/{n}", file=out)
    max_err = err.max(axis=1)
    bound = f" (eps = {eps:g}; within: {int((max_err <= eps).sum())}/{n})" if eps else ""
    print(f"  max_k |y_k - q_k|: worst {max_err.max():.6g}{bound}", file=out)
    print(f"  u_k in U for all k: {int(admissible.sum())}/{n}", file=out)
    if view.events:
        print("  event times (s: number of realizations):", file=out)
        for label, times in view.events.items():
            finite = times[np.isfinite(times)]
            values, counts = np.unique(finite, return_counts=True)
            parts = [f"{v:g}: {c}" for v, c in zip(values, counts, strict=True)]
            if finite.size < n:
                parts.append(f"never: {n - finite.size}")
            print(f"    {label}: {', '.join(parts)}", file=out)
    for event in view.abstract_events:
        print(f"  abstract {event}", file=out)
    ok = bool((rho >= 0).all() and admissible.all() and (eps is None or (max_err <= eps).all()))
    print(f"  verdict: {'all guarantees hold' if ok else 'VIOLATED'}", file=out)
    return ok


def _section5_figures(scenario: Any, view: RunView, fig_dir: Path) -> list[Path]:
    """Paper Figs. 1–4 from the closed loop, as the book's Section V chapter draws them.

    Tightened regions and ε-tube, target bands and entering/leaving times, the certified
    one-step error, the bounds of U and U′.
    """
    t, q, y, u, v = view.times, view.q, view.y, view.u, view.v
    eps, c, regions = scenario.eps, view.result.concrete, scenario.regions
    one_step = check_relation(scenario.concrete, scenario.abstract, scenario.interface,
                              eps=eps).check("Def. 3.3 (ii)").value
    enter = np.concatenate([np.asarray(c.enter[n], float) for n in scenario.target_regions])
    leave = np.concatenate([np.asarray(c.leave[n], float) for n in scenario.target_regions])
    enter, leave = enter[np.isfinite(enter)], leave[np.isfinite(leave)]  # NaN: never
    figs = {
        "fig1": plotting.fig1_workspace(
            regions, y, q, eps=eps, tightened=plotting.tightened_regions(regions, eps=eps)),
        "fig2": plotting.fig2_components(t, y, q, _task_windows(scenario.formula),
                                         bands=scenario.target_regions,
                                         events={"entering": enter, "leaving": leave}),
        "fig3": plotting.fig3_error(t, view.errors, eps=eps, bound=one_step),
        "fig4": plotting.fig4_inputs(t, u, v, U_bounds=scenario.concrete.U,
                                     V_bounds=scenario.abstract.V),
    }
    written: list[Path] = []
    for stem, fig in figs.items():
        written.extend(plotting.save_figure(fig, stem, fig_dir))
    return written


def _example41_figure(fig_dir: Path) -> list[Path]:
    """The exact satisfiable sets of Example 4.1 beside the paper's two radii."""
    exact = example41_exact()
    abstract_set = r"\mathbb{S}^{\Sigma'}_{\varphi^\varepsilon}"
    labels = (r"$\mathbb{S}^{\Sigma}_{\varphi}$ (direct)", f"${abstract_set}$ (abstract)",
              rf"${abstract_set} \oplus B_\varepsilon$ (hierarchical)")
    computed = dict(zip(labels, (exact.direct_radius, exact.abstract_radius,
                                 exact.hierarchical_radius), strict=True))
    # the paper states the first two radii only
    stated = dict(zip(labels[:2], (PAPER_CONCRETE, PAPER_ABSTRACT), strict=True))
    fig = plotting.fig_example41({k: float(r) for k, r in computed.items()},
                                 {k: float(r) for k, r in stated.items()})
    return plotting.save_figure(fig, "example41", fig_dir)


def _book_pages(slugs: Sequence[str]) -> str:
    """``"chapter 6 (section5.html), chapter 5 (example41.html)"`` from ``book/_toc.yml``, or
    ``""`` outside a source checkout (no book to point at)."""
    from hierstl.errors import TocError
    from hierstl.report import chapter

    try:
        return ", ".join(f"{c.label} ({c.href})" for c in map(chapter, slugs))
    except TocError:
        return ""


def cmd_figures(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """The ``figures`` command (``make figures``); a handler as described in :func:`main`."""
    fig_dir, log_dir = Path(args.figures), Path(args.logs)
    progress = _Progress(7, err, args.quiet)
    scenario = progress("Section V scenario", lambda: _scenario("section5"))
    tree = progress("tTLT construction (Algorithm 1)", scenario.initialize)
    controller = scenario.controller(tree)
    view = progress(f"closed loop (Algorithm 2), {args.realizations} realizations",
                    lambda: _closed_loop(scenario, args.realizations, args.seed, False,
                                         controller))
    written = list(progress("Figs. 1-4", lambda: _section5_figures(scenario, view, fig_dir)))

    def recording() -> None:
        tubes, mismatches = _active_tubes(view)
        info = record_run(log_dir / "section5.rrd", view.times, scenario.regions, view.q,
                          view.y, view.u, view.v, view.errors, tubes, eps=scenario.eps,
                          recording_id="hierstl-section5")
        written.append(info.path)
        shown = sum(tube is not None for tube in tubes)
        note = f"; {mismatches} lookups did not contain z_k, left out" if mismatches else ""
        if not args.quiet:
            print(f" (active tube at {shown}/{len(tubes)} steps{note})", end="", file=err)

    progress("rerun recording", recording)
    written.extend(progress("Example 4.1 figure", lambda: _example41_figure(fig_dir)))
    ok = progress("report", lambda: _print_run_report("section5", view, scenario.eps, out))
    for path in written:
        print(f"wrote {path}", file=out)
    pages = _book_pages(("section5", "example41"))
    if pages:
        print(f"the book shows these figures in {pages}", file=out)
    return 0 if ok else 1


def cmd_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """The ``run`` command: a closed-loop report; a handler as described in :func:`main`."""
    progress = _Progress(2, err, args.quiet)
    scenario = progress(f"scenario {args.scenario}", lambda: _scenario(args.scenario))
    result = progress(f"closed loop, {args.realizations} realizations",
                      lambda: _closed_loop(scenario, args.realizations, args.seed,
                                           args.extreme))
    ok = _print_run_report(args.scenario, result, scenario.eps, out)
    return 0 if ok else 1


def cmd_check(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """The ``check`` command: the relation checks or certificates; a handler as described in
    :func:`main`."""
    progress = _Progress(1, err, args.quiet)
    if args.scenario in SCENARIOS:
        reports, second = progress(f"relation checks, {args.scenario}",
                                   lambda: (_relation_reports(args.scenario), []))
    else:
        reports, second = progress(f"certificate and relation checks, {args.scenario}",
                                   lambda: _certificate_reports(args.scenario))
    for report in reports:
        print(str(report), file=out)
    for report in second:
        print("second opinion, the general checker of Def. 3.3 (not counted in the verdicts):",
              file=out)
        print(str(report), file=out)
    verdicts = [str(report.verdict) for report in reports]
    print(f"verdicts: {', '.join(verdicts)}", file=out)
    return 0 if all(v == "CERTIFIED" for v in verdicts) else 1


# --------------------------------------------------------------------------------------------
# parser
# --------------------------------------------------------------------------------------------


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from exc
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from exc
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {value}")
    return value


def _directory(text: str) -> str:
    """An output directory: missing (created later) or an existing directory, never a file."""
    path = Path(text)
    for parent in (path, *path.parents):
        if parent.exists() and not parent.is_dir():
            raise argparse.ArgumentTypeError(f"{str(parent)!r} exists and is not a directory")
    return text


def _add_run_options(parser: argparse.ArgumentParser) -> None:
    """``-n/--realizations`` and ``--seed``, shared by the commands that simulate."""
    parser.add_argument("-n", "--realizations", type=_positive_int, default=100, metavar="N",
                        help="disturbance realizations (default: 100, as in the paper)")
    parser.add_argument("--seed", type=_seed, default=0, help="disturbance seed (default: 0)")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m hierstl``.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = argparse.ArgumentParser(
        prog="python -m hierstl", description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    figures = sub.add_parser(
        "figures", help="write every figure and the rerun recording (make figures)",
        description="Recompute Section V (Figs. 1-4) and Example 4.1 and write PNG + SVG files "
                    "and logs/section5.rrd.")
    figures.add_argument("--figures", default="figures", metavar="DIR", type=_directory,
                         help="directory for fig1-fig4 and example41 .png/.svg (default: figures)")
    figures.add_argument("--logs", default="logs", metavar="DIR", type=_directory,
                         help="directory for section5.rrd (default: logs)")
    _add_run_options(figures)
    figures.set_defaults(handler=cmd_figures)

    run = sub.add_parser(
        "run", help="simulate a scenario for N realizations and print a report",
        description="Run the hierarchical closed loop (Algorithms 1-2) and report robustness, "
                    "output error and input admissibility of every realization.")
    run.add_argument("--scenario", choices=tuple(RUN_SCENARIOS), default="section5",
                     help="section5 and example41 (the paper), double_integrator and unicycle "
                          "(ours: 4-D and nonlinear 3-D systems under a 2-D abstraction)")
    _add_run_options(run)
    run.add_argument("--extreme", action="store_true",
                     help="draw disturbances from the vertices of W instead of uniformly")
    run.set_defaults(handler=cmd_run)

    check = sub.add_parser(
        "check", help="print the simulation-relation checks (Definitions 3.1-3.3, Theorem 3.1)",
        description="Check the robust approximate simulation relation for a scenario and print "
                    "each verdict with its evidence.")
    check.add_argument("--scenario", choices=CHECK_SCENARIOS, default="section5",
                       help="section5 and example41 (the paper: Def. 3.3, Theorem 3.1), "
                            "double_integrator and unicycle (ours: their exact certificates)")
    check.set_defaults(handler=cmd_check)

    from hierstl.campaign.command import add_campaign_command  # campaign: grids of jobs on Dask

    add_campaign_command(sub)
    return parser


def main(argv: Sequence[str] | None = None, out: TextIO | None = None,
         err: TextIO | None = None) -> int:
    """Run the command line; returns the exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default: ``sys.argv[1:]``).
    out, err : text streams, optional
        Where reports and progress lines go (default: stdout, stderr).

    Returns
    -------
    int
        0 when every guarantee holds / every verdict is CERTIFIED, 1 otherwise (2: usage error,
        raised by argparse as SystemExit).

    Notes
    -----
    Each command's handler (``cmd_figures``, ``cmd_run``, ``cmd_check``,
    ``hierstl.campaign.command.cmd_campaign``) is called as ``handler(args, out, err)``:
    the parsed command line, the stream for the report and the one for progress lines; what it
    returns is the exit status.
    """
    out = out or sys.stdout
    err = err or sys.stderr
    args = build_parser().parse_args(argv)
    return int(args.handler(args, out, err))
