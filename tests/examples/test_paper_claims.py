"""The claims reports read their Monte Carlo numbers from the one public Monte Carlo run, so a
chapter that draws that run shows the numbers the claims table lists."""

import numpy as np

from hierstl.examples import section5_systems
from hierstl.examples.paper_claims import monte_carlo_closed_loop, section5_report


def test_the_claims_monte_carlo_is_the_public_run():
    con, ab, itf = section5_systems()
    cl = monte_carlo_closed_loop(con, ab, itf, 0.6, n_runs=100, n_steps=40, seed=0)
    report = section5_report(seed=0)
    assert report.number("Monte Carlo: max ‖y_k − q_k‖, k ≥ 1 (100 runs × 40 steps)") == \
        float(cl.output_error[:, 1:].max())
    assert report.number("Monte Carlo: max |u_i|") == float(np.abs(cl.concrete.u).max())
