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
    Theorem 3.1) for a scenario.

The command line only wires the library together: every number comes from
:mod:`hierstl.examples`, :mod:`hierstl.hierarchy` and :mod:`hierstl.relation`. When one of those
layers is missing the command stops with a message naming it (exit status 2).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np

__all__ = ["MissingLayerError", "build_parser", "main"]

DESCRIPTION = """\
hierstl reproduces, checks and extends P. Yu and D. V. Dimarogonas, "Hierarchical control for
uncertain discrete-time nonlinear systems under signal temporal logic specifications".

  python -m hierstl figures --figures figures --logs logs   # every figure + logs/section5.rrd
  python -m hierstl run --scenario section5 -n 100 --seed 0  # closed loop, printed report
  python -m hierstl check --scenario section5                # simulation-relation checks

`make figures` runs the first command; open the recording with `rerun logs/section5.rrd`.
"""

SCENARIOS = ("section5", "example41")


class MissingLayerError(RuntimeError):
    """A library layer the command needs is not available (yet)."""


def _require(module: str, name: str, purpose: str) -> Any:
    """Import ``module.name`` or raise :class:`MissingLayerError` saying what needs it."""
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        raise MissingLayerError(
            f"{purpose} needs `{module}.{name}`, but `{module}` cannot be imported ({exc}). "
            "That layer of the library has not landed yet."
        ) from exc
    try:
        return getattr(mod, name)
    except AttributeError as exc:
        raise MissingLayerError(
            f"{purpose} needs `{module}.{name}`, which `{module}` does not define (yet)."
        ) from exc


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
    factory = _require("hierstl.examples", name, f"scenario `{name}`")
    return factory()


def _closed_loop(scenario: Any, n_realizations: int, seed: int, extreme: bool) -> Any:
    closed_loop = _require("hierstl.hierarchy", "closed_loop", "the closed-loop simulation")
    return closed_loop(scenario, n_realizations=n_realizations, seed=seed,
                       extreme_disturbances=extreme)


#: The paper's precision ε per scenario (Example 4.1: ε = 0.5; Section V: ε = 0.6).
PAPER_EPS = {"example41": 0.5, "section5": 0.6}


def _relation_reports(name: str) -> list[Any]:
    """Def. 3.3 checked directly; for Example 4.1 also Theorem 3.1 with the paper's constants
    (V = ‖x − z‖, α̲ = ᾱ = σ = identity, γ = 0.5). Section V states no such constants."""
    systems = _require("hierstl.relation", f"{name}_systems", "`check`")
    check_relation = _require("hierstl.relation", "check_relation", "`check`")
    concrete, abstract, interface = systems()
    eps = PAPER_EPS[name]
    reports = [check_relation(concrete, abstract, interface, eps)]
    if name == "example41":
        check_theorem31 = _require("hierstl.relation", "check_theorem31", "`check`")
        norm_v = _require("hierstl.relation", "NormSimulationFunction", "`check`")
        reports.append(check_theorem31(concrete, abstract, interface, norm_v.identity(2),
                                       1.0, 1.0, 1.0, 0.5, eps))
    return reports


# --------------------------------------------------------------------------------------------
# commands
# --------------------------------------------------------------------------------------------


def _print_run_report(name: str, result: Any, eps: float | None, out: TextIO) -> bool:
    """Print the per-realization report; return whether every realization met the guarantees."""
    rho = np.asarray(result.robustness, dtype=float)
    err = np.asarray(result.errors, dtype=float)
    admissible = np.asarray(result.inputs_admissible, dtype=bool)
    n = rho.size
    print(f"scenario {name}: {n} realizations, {err.shape[1]} samples", file=out)
    print(f"  abstract run: robustness of phi^eps = {float(result.abstract_robustness):.6g}",
          file=out)
    print(f"  robustness of phi over realizations: min {rho.min():.6g}, "
          f"median {np.median(rho):.6g}, max {rho.max():.6g}; satisfied {int((rho >= 0).sum())}"
          f"/{n}", file=out)
    max_err = err.max(axis=1)
    bound = f" (eps = {eps:g}; within: {int((max_err <= eps).sum())}/{n})" if eps else ""
    print(f"  max_k |y_k - q_k|: worst {max_err.max():.6g}{bound}", file=out)
    print(f"  u_k in U for all k: {int(admissible.sum())}/{n}", file=out)
    events = getattr(result, "events", None)
    if events:
        print("  events (time in s: realizations):", file=out)
        for label, times in events.items():
            values, counts = np.unique(np.asarray(times, dtype=float), return_counts=True)
            text = ", ".join(f"{v:g}: {c}" for v, c in zip(values, counts, strict=True))
            print(f"    {label}: {text}", file=out)
    ok = bool((rho >= 0).all() and admissible.all() and (eps is None or (max_err <= eps).all()))
    print(f"  verdict: {'all guarantees hold' if ok else 'VIOLATED'}", file=out)
    return ok


def cmd_figures(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from hierstl import plotting
    from hierstl.recording import record_run

    fig_dir, log_dir = Path(args.figures), Path(args.logs)
    progress = _Progress(6, err, args.quiet)
    scenario = progress("Section V scenario", lambda: _scenario("section5"))
    result = progress(f"closed loop, {args.realizations} realizations",
                      lambda: _closed_loop(scenario, args.realizations, args.seed, False))
    t, q, y, u, v = result.times, result.q, result.y, result.u, result.v
    regions = scenario.regions
    windows = getattr(scenario, "windows", None)
    written: list[Path] = []

    def section5_figures() -> None:
        figs = {
            "fig1": plotting.fig1_workspace(regions, y, q),
            "fig2": plotting.fig2_components(t, y, q, windows),
            "fig3": plotting.fig3_error(t, result.errors, scenario.eps),
            "fig4": plotting.fig4_inputs(t, u, v, scenario.U, scenario.V),
        }
        for stem, fig in figs.items():
            written.extend(plotting.save_figure(fig, stem, fig_dir))

    progress("Figs. 1-4", section5_figures)
    progress("rerun recording", lambda: written.append(record_run(
        log_dir / "section5.rrd", t, regions, q, y, u, v, result.errors,
        getattr(result, "active_tubes", None), eps=scenario.eps).path))

    def example41_figure() -> None:
        example = _scenario("example41")
        fig = plotting.fig_example41(example)
        written.extend(plotting.save_figure(fig, "example41", fig_dir))

    progress("Example 4.1", example41_figure)
    progress("report", lambda: _print_run_report("section5", result, scenario.eps, out))
    for path in written:
        print(f"wrote {path}", file=out)
    return 0


def cmd_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    progress = _Progress(2, err, args.quiet)
    scenario = progress(f"scenario {args.scenario}", lambda: _scenario(args.scenario))
    result = progress(f"closed loop, {args.realizations} realizations",
                      lambda: _closed_loop(scenario, args.realizations, args.seed,
                                           args.extreme))
    ok = _print_run_report(args.scenario, result, getattr(scenario, "eps", None), out)
    return 0 if ok else 1


def cmd_check(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    progress = _Progress(1, err, args.quiet)
    reports = progress(f"relation checks, {args.scenario}",
                       lambda: _relation_reports(args.scenario))
    for report in reports:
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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m hierstl``."""
    parser = argparse.ArgumentParser(
        prog="python -m hierstl", description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines on stderr")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    figures = sub.add_parser(
        "figures", help="write every figure and the rerun recording (make figures)",
        description="Recompute Section V (Figs. 1-4) and Example 4.1 and write PNG + SVG files "
                    "and logs/section5.rrd.")
    figures.add_argument("--figures", default="figures", metavar="DIR",
                         help="directory for fig1-fig4 and example41 .png/.svg (default: figures)")
    figures.add_argument("--logs", default="logs", metavar="DIR",
                         help="directory for section5.rrd (default: logs)")
    figures.add_argument("-n", "--realizations", type=_positive_int, default=100, metavar="N",
                         help="disturbance realizations (default: 100, as in the paper)")
    figures.add_argument("--seed", type=int, default=0, help="disturbance seed (default: 0)")
    figures.set_defaults(handler=cmd_figures)

    run = sub.add_parser(
        "run", help="simulate a scenario for N realizations and print a report",
        description="Run the hierarchical closed loop (Algorithms 1-2) and report robustness, "
                    "output error and input admissibility of every realization.")
    run.add_argument("--scenario", choices=SCENARIOS, default="section5")
    run.add_argument("-n", "--realizations", type=_positive_int, default=100, metavar="N")
    run.add_argument("--seed", type=int, default=0)
    run.add_argument("--extreme", action="store_true",
                     help="draw disturbances from the vertices of W instead of uniformly")
    run.set_defaults(handler=cmd_run)

    check = sub.add_parser(
        "check", help="print the simulation-relation checks (Definitions 3.1-3.3, Theorem 3.1)",
        description="Check the robust approximate simulation relation for a scenario and print "
                    "each verdict with its evidence.")
    check.add_argument("--scenario", choices=SCENARIOS, default="section5")
    check.set_defaults(handler=cmd_check)
    return parser


def main(argv: Sequence[str] | None = None, out: TextIO | None = None,
         err: TextIO | None = None) -> int:
    """Run the command line; returns the exit status."""
    out = out or sys.stdout
    err = err or sys.stderr
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args, out, err))
    except MissingLayerError as exc:
        print(f"\nerror: {exc}", file=err)
        return 2
