"""The ``stlpy`` kind against the contract of ``hierstl.interop.stlpy.run_scenario``: the rows
through a stand-in module with that contract (no stlpy run needed), the refusals of unknown
options and bad option values through the real module, so that they fail if the names the
campaign reads and the names interop defines disagree (issue 18, item 12)."""

import sys
import types

import pytest

from hierstl.campaign import Job, parse_grid
from hierstl.campaign.run import execute
from hierstl.errors import GridError


class _Result:
    def __init__(self, **kw):
        self.kw = kw

    def row(self):
        kw = self.kw
        ok = kw["backend"] != "milp"
        return {"scenario": kw["scenario"], "backend": kw["backend"], "seed": kw["seed"],
                "w_bar": kw["w_bar"], "eps": 0.1, "n_runs": kw["n_runs"] if ok else 0,
                "success": ok, "success_rate": 1.0 if ok else 0.0,
                "worst_robustness": 0.05 * (1 + kw["seed"]) if ok else float("nan"),
                "construct_seconds": 0.01, "online_seconds": 0.02, "total_seconds": 0.03,
                "status": "ok" if ok else "infeasible",
                "message": "" if ok else "MILP infeasible at T=3"}


@pytest.fixture
def interop(monkeypatch):
    module = types.ModuleType("hierstl.interop.stlpy")
    module.SCENARIOS = ("random_multitarget", "reach_avoid")
    module.BACKENDS = ("ttlt", "milp", "gradient", "direct")
    module.OPTIONS = ("T", "speed")

    def run_scenario(scenario, n_runs=100, seed=0, backend="ttlt", w_bar=0.01, **options):
        return _Result(scenario=scenario, n_runs=n_runs, seed=seed, backend=backend,
                       w_bar=w_bar, **options)

    module.run_scenario = run_scenario
    monkeypatch.setitem(sys.modules, "hierstl.interop.stlpy", module)
    return module


GRID = """
[campaign]
kind = "stlpy"
[fixed]
scenario = "random_multitarget"
n_runs = 10
w_bar = 0
{extra}
[sweep]
backend = ["ttlt", "milp", "gradient"]
seed = {{ start = 0, stop = 4 }}
"""


def test_grid_of_the_stlpy_kind(interop):
    campaign = parse_grid(GRID.format(extra="T = 12"))
    assert len(campaign.jobs) == 12
    job = campaign.jobs[0]
    assert job.params == {"scenario": "random_multitarget", "n_runs": 10, "seed": 0,
                          "backend": "ttlt", "w_bar": 0.0, "T": 12}
    assert isinstance(job.params["w_bar"], float)  # 0 and 0.0 are one job


@pytest.mark.parametrize(("extra", "names"), [
    ("horizon = 12", ["unknown key 'horizon'", "T, ball_facets", "scenario_seed, ", "speed"]),
    ('backend_x = "a"', ["'backend_x'"]),
    ('disturbances = "gaussian"', ["option disturbances", "'uniform' or 'extreme'",
                                   "'gaussian'"]),
    ("milp_time_limit = -5", ["option milp_time_limit", "> 0", "-5"]),
    ("gradient_cap = inf", ["option gradient_cap", "inf"]),
    ("T = 0", ["option T", "integer >= 1"]),
])
def test_unknown_options_and_bad_option_values_are_refused_by_name(extra, names):
    """The real hierstl.interop.stlpy (its OPTIONS)."""
    with pytest.raises(GridError) as info:
        parse_grid(GRID.format(extra=extra), source="g.toml")
    for name in names:
        assert name in str(info.value)


def test_every_option_of_run_scenario_is_accepted():
    from hierstl.interop.stlpy import OPTIONS

    assert isinstance(OPTIONS, frozenset) and {"T", "milp_time_limit"} <= OPTIONS
    values = {"disturbances": '"extreme"', "T": "12", "rule": '"nearest"', "overlap": "true"}
    for name in sorted(OPTIONS):
        extra = f"{name} = {values.get(name, '1.0')}"
        try:
            parse_grid(GRID.format(extra=extra))
        except GridError as exc:  # a type or value check of that option, never "unknown key"
            assert "unknown key" not in str(exc), (name, exc)


def test_unknown_scenario_or_backend_is_refused(interop):
    with pytest.raises(GridError, match="scenario: expected one of 'random_multitarget'.*"
                                        "'RandomMultitarget'"):
        parse_grid(GRID.format(extra="").replace('"random_multitarget"',
                                                 '"RandomMultitarget"'))
    with pytest.raises(GridError, match="backend: expected one of.*'micp'"):
        parse_grid(GRID.format(extra="").replace('"milp"', '"micp"'))


def test_rows_follow_the_contract(interop):
    result, status, message = execute(Job("stlpy", {"scenario": "random_multitarget",
                                                    "backend": "ttlt", "seed": 2, "n_runs": 10,
                                                    "w_bar": 0.01}))
    assert (status, message) == ("ok", "")
    assert result["worst_robustness"] == pytest.approx(0.15)
    assert {"scenario", "backend", "seed", "n_runs", "w_bar"}.isdisjoint(result)
    result, status, message = execute(Job("stlpy", {"scenario": "random_multitarget",
                                                    "backend": "milp", "seed": 0, "n_runs": 10,
                                                    "w_bar": 0.01}))
    assert (status, message) == ("infeasible", "MILP infeasible at T=3")
    assert result["returned_n_runs"] == 0 and result["success"] is False
