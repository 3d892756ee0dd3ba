"""Grids: TOML → jobs with stable keys; bad grids give errors naming the key."""

import typing
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hierstl.campaign import Job, load_grid, parse_grid
from hierstl.campaign.kinds import CLOSED_LOOP_SCENARIOS, ClosedLoopScenario
from hierstl.errors import GridError
from hierstl.isolation import run_in_child

CAMPAIGNS = Path(__file__).resolve().parents[2] / "benchmarks" / "campaigns"

CLOSED_LOOP = """
[campaign]
kind = "closed_loop"
timeout = 30

[fixed]
n_runs = 5

[sweep]
scenario = ["unicycle", "double_integrator"]
seed = { start = 0, stop = 6, step = 2 }
"""


def test_product_in_grid_order_with_signature_order_of_parameters():
    campaign = parse_grid(CLOSED_LOOP, source="g.toml", name="g")
    assert campaign.kind == "closed_loop" and campaign.timeout == 30.0 and campaign.name == "g"
    pairs = [(j.params["scenario"], j.params["seed"]) for j in campaign.jobs]
    assert pairs == [("unicycle", 0), ("unicycle", 2), ("unicycle", 4),
                     ("double_integrator", 0), ("double_integrator", 2),
                     ("double_integrator", 4)]
    # columns follow closed_loop_job's signature, not the file
    assert list(campaign.jobs[0].params) == ["scenario", "seed", "n_runs"]
    assert len({j.key for j in campaign.jobs}) == 6


def test_keys_do_not_depend_on_the_order_of_the_file_or_int_for_float():
    a = parse_grid('[campaign]\nkind = "probe"\n[fixed]\nvalue = 1\nseconds = 0.5\n'
                   '[sweep]\naction = ["return", "sleep"]\n')
    b = parse_grid('[sweep]\naction = ["sleep", "return"]\n[fixed]\nseconds = 0.5\n'
                   'value = 1.0\n[campaign]\nkind = "probe"\n')
    assert {j.key for j in a.jobs} == {j.key for j in b.jobs}
    assert a.jobs[0].params["value"] == 1.0 and isinstance(a.jobs[0].params["value"], float)


def test_sweep_blocks_are_a_union_without_duplicates():
    campaign = parse_grid("""
[campaign]
kind = "probe"
[[sweep]]
action = ["return"]
value = [1.0, 2.0]
[[sweep]]
action = ["return", "raise"]
value = [2.0]
""")
    assert [(j.params["action"], j.params["value"]) for j in campaign.jobs] == [
        ("return", 1.0), ("return", 2.0), ("raise", 2.0)]


params = st.dictionaries(st.text("abcdefgh_", min_size=1, max_size=6),
                         st.one_of(st.integers(), st.text(max_size=5), st.booleans(),
                                   st.floats(allow_nan=False)), max_size=5)


@given(params, st.randoms())
def test_key_is_invariant_under_parameter_order(p, rnd):
    items = list(p.items())
    rnd.shuffle(items)
    assert Job("probe", p).key == Job("probe", dict(items)).key


@given(params, params)
def test_different_jobs_have_different_keys(p, q):
    if p != q or any(type(p[k]) is not type(q[k]) for k in p):
        assert Job("probe", p).key != Job("probe", q).key
    assert Job("probe", p).key != Job("closed_loop", p).key


@pytest.mark.parametrize(("text", "names"), [
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenari = "unicycle"', ["[fixed]", "'scenari'",
                                                                         "scenario, seed"]),
    ('[campaign]\nkind = "closed_loop"\n[sweep]\nsede = [1]\nscenario = ["unicycle"]',
     ["[sweep]", "'sede'"]),
    ('[campaign]\nkind = "closed_loop"\ntimout = 3\n[fixed]\nscenario = "unicycle"',
     ["[campaign]", "'timout'"]),
    ('[campaign]\nkind = "closed_loop"\n[fixd]\nscenario = "unicycle"', ["'fixd'", "top level"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nseed = 1', ["'scenario'", "needs"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "mars"', ["scenario", "'mars'",
                                                                      "'unicycle'"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "unicycle"\nseed = 1.5',
     ["seed", "expected int", "1.5"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "unicycle"\nn_runs = true',
     ["n_runs", "expected int"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "unicycle"\n[sweep]\nseed = 3',
     ["[sweep] seed", "list", "[fixed]"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "unicycle"\n[sweep]\nseed = []',
     ["seed", "empty"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "unicycle"\n[sweep]\n'
     'seed = {start = 0, end = 3}', ["seed", "range", "end"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "unicycle"\n[sweep]\n'
     'scenario = ["unicycle"]', ["'scenario'", "also in [fixed]"]),
    ('[campaign]\nkind = "closed_loop"\n[fixed]\nscenario = "unicycle"\nseed = [1, 2]',
     ["seed", "[1, 2]"]),
    ('[campaign]\nkind = "probe"\n[fixed]\nvalue = {a = 1}', ["value", "number, string or"]),
    ('[campaign]\nkind = "warp_drive"', ["'warp_drive'", "closed_loop", "probe"]),
    ('[campaign]\nkind = "no_such_module_xyz:f"', ["no_such_module_xyz"]),
    ("[fixed]\nvalue = 1", ["'kind'", "missing"]),
    ('[campaign]\nkind = "probe"\ntimeout = -1', ["timeout", "-1"]),
    ('[campaign]\nkind = "probe"\n[fixed]\nvalue = \nseconds = 1', ["invalid TOML", "line 4"]),
])
def test_bad_grids_name_the_key(text, names):
    with pytest.raises(GridError) as info:
        parse_grid(text, source="grid.toml")
    message = str(info.value)
    assert message.startswith("grid.toml:")
    for name in names:
        assert name in message


def test_missing_file_is_a_grid_error(tmp_path):
    with pytest.raises(GridError, match="nothere.toml: cannot read"):
        load_grid(tmp_path / "nothere.toml")


def test_closed_loop_choices_are_the_registered_scenarios():
    assert set(typing.get_args(ClosedLoopScenario)) == set(CLOSED_LOOP_SCENARIOS)


@pytest.mark.parametrize("name", ["smoke", "probe", "tradeoff"])
def test_example_grids_parse(name):
    campaign = load_grid(CAMPAIGNS / f"{name}.toml")
    assert campaign.name == name and campaign.out == Path(f"{name}.parquet")
    assert len(campaign.jobs) == {"smoke": 12, "probe": 6, "tradeoff": 21}[name]


def test_random_multitarget_grid():
    path = CAMPAIGNS / "random_multitarget.toml"
    campaign = load_grid(path)
    assert len(campaign.jobs) == 600
    assert {j.params["backend"] for j in campaign.jobs} == {"ttlt", "milp", "gradient"}
    # one random instance per job (scenario_seed); one disturbance seed, the stretched horizon
    assert {j.params["scenario_seed"] for j in campaign.jobs} == set(range(200))
    assert {j.params["seed"] for j in campaign.jobs} == {0}
    assert {j.params["T"] for j in campaign.jobs} == {80}
    assert len({j.key for j in campaign.jobs}) == 600


def test_a_huge_grid_is_not_expanded_and_is_refused_above_max_jobs():
    text = ('[campaign]\nkind = "probe"\n[sweep]\nvalue = { start = 0, stop = 10000000000 }\n'
            'action = ["return", "sleep"]\n')
    with pytest.raises(GridError, match="20000000000 jobs, more than the limit of 100000.*"
                                        "--max-jobs"):
        parse_grid(text)
    # allowed when the limit is raised: nothing is expanded (checked in a child capped at
    # 1 GiB, so that a regression cannot take the machine's memory)
    outcome = run_in_child(_first_jobs_of_a_huge_grid, (text,), timeout=120,
                           start_method="fork", memory_limit=2**30)
    assert outcome.ok, outcome.message
    assert outcome.value == (2 * 10**10, [{"action": "return", "value": 0.0},
                                          {"action": "sleep", "value": 0.0},
                                          {"action": "return", "value": 1.0}])


def _first_jobs_of_a_huge_grid(text):
    campaign = parse_grid(text, max_jobs=10**11)
    first = [job.params for job, _ in zip(campaign.iter_jobs(), range(3), strict=False)]
    return campaign.n_jobs, first


def test_lazy_jobs_equal_the_product_without_duplicates_across_blocks():
    campaign = parse_grid("""
[campaign]
kind = "probe"
[[sweep]]
action = ["return", "return"]
value = { start = 0, stop = 3 }
[[sweep]]
action = ["return", "raise"]
value = [1, 2.0, 7]
""")
    params = [(j.params["action"], j.params["value"]) for j in campaign.iter_jobs()]
    assert params == [("return", 0.0), ("return", 1.0), ("return", 2.0), ("return", 7.0),
                      ("raise", 1.0), ("raise", 2.0), ("raise", 7.0)]
    assert campaign.n_jobs == 7 and campaign.size_bound == 9
    assert len({j.key for j in campaign.jobs}) == 7


@pytest.mark.parametrize("timeout", ["inf", "nan", "2147484", "1e300", "0"])
def test_timeouts_the_timers_cannot_hold_are_refused(timeout):
    with pytest.raises(GridError, match="timeout"):
        parse_grid(f'[campaign]\nkind = "probe"\ntimeout = {timeout}\n')


def test_an_imported_kind_needs_the_explicit_flag_and_nothing_is_imported_without_it(tmp_path,
                                                                                     monkeypatch):
    marker = tmp_path / "imported"
    (tmp_path / "grid_payload.py").write_text(
        f"open({str(marker)!r}, 'w').close()\n\ndef job(x: int = 0):\n    return {{'x2': 2 * x}}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    text = '[campaign]\nkind = "grid_payload:job"\n[sweep]\nx = [1, 2]\n'
    for kind in ("grid_payload:job", "os:system"):
        with pytest.raises(GridError, match="as trusted as code.*--allow-imported-kinds"):
            parse_grid(text.replace("grid_payload:job", kind))
    assert not marker.exists()  # refused before the module was imported
    campaign = parse_grid(text, allow_imports=True)
    assert marker.exists() and campaign.n_jobs == 2


def test_a_kind_that_is_not_a_function_is_refused():
    with pytest.raises(GridError, match="kind.*'math:pi'.*not a function"):
        parse_grid('[campaign]\nkind = "math:pi"\n', allow_imports=True)
