"""Robust design against independent computations: the ride measures of RideAnalysis,
central differences, a brute-force grid, and a fresh Monte Carlo run."""

from __future__ import annotations

import numpy as np
import pytest

import suspension as s
from suspension import InputError, Parameters
from suspension.design import DesignProblem, RoadCase, apply, functions, optimise
from suspension.ride import RideAnalysis
from suspension.stochastic import ProbabilisticModel

CORNERS = ("dd", "di", "td", "ti")
FOUR = {"K_front": (5e4, 4e5), "K_rear": (5e4, 4e5), "R_front": (2e3, 4e4),
        "R_rear": (2e3, 4e4)}


def test_graph_equals_the_ride_analysis_of_the_nominal_platform():
    """The CasADi graph (real 14 x 14 solves per frequency) against RideAnalysis (modal
    sums in NumPy or the Numba kernel) on the same grid, two road cases."""
    p = Parameters.paper().replace(K_arb_d=2e5)
    cases = (RoadCase("C", 20.0), RoadCase("D", 12.0, weight=2.0))
    prob = DesignProblem({**FOUR, "K_arb_d": (0.0, 5e5)}, cases=cases,
                         model=ProbabilisticModel.paper(0.05, mean=p))
    F = functions(prob, robust=False)
    x = np.array([p.K_dd, p.K_td, p.R_dd, p.R_td, p.K_arb_d])
    obj, g, _, _ = (np.array(v).ravel() for v in F(x))
    ref = [RideAnalysis(c.road_class, c.speed_mps, freqs_hz=prob.freqs_hz).measures(p)
           for c in cases]
    a_w = (1 * ref[0]["a_w"][0] + 2 * ref[1]["a_w"][0]) / 3
    assert obj[0] == pytest.approx(a_w, rel=1e-9)
    expected = [m[f"{kind}_{c}"][0] for m in ref for kind in ("tire_load", "travel")
                for c in CORNERS]
    np.testing.assert_allclose(g, expected, rtol=1e-9)


def test_gradients_by_ad_equal_central_differences():
    prob = DesignProblem(FOUR, n_samples=20, seed=3)
    F = functions(prob)
    x = np.array([1.3e5, 1.8e5, 9e3, 1.4e4])
    _, _, do, dg = F(x)
    do, dg = np.array(do).ravel(), np.array(dg)
    for i in range(4):
        h = 1e-5 * x[i]
        e = np.zeros(4)
        e[i] = h
        up, down = F(x + e), F(x - e)
        fd_o = (float(up[0]) - float(down[0])) / (2 * h)
        fd_g = (np.array(up[1]).ravel() - np.array(down[1]).ravel()) / (2 * h)
        assert do[i] == pytest.approx(fd_o, rel=1e-6)
        np.testing.assert_allclose(dg[:, i], fd_g, rtol=1e-6, atol=1e-12 * np.abs(dg).max())


def test_two_variable_optimum_matches_a_brute_force_grid():
    """Dampers front and rear, the same sample-average objective and constraints on a
    25 x 25 grid: IPOPT's optimum lies within one grid cell of the grid's best feasible
    point, and is no worse than it."""
    prob = DesignProblem({"R_front": (2e3, 4e4), "R_rear": (2e3, 4e4)}, n_samples=16,
                         seed=2, travel_limit_m=0.014, tire_load_limit=0.25)
    F = functions(prob, derivatives=False)  # values only: a tenth of the time
    grid = np.linspace(2e3, 4e4, 25)
    best, best_x = np.inf, None
    for a in grid:
        for b in grid:
            o, g = F(np.array([a, b]))
            ok = np.all(np.array(g).ravel() <= np.array([0.25] * 4 + [0.014] * 4))
            if ok and float(o) < best:
                best, best_x = float(o), np.array([a, b])
    assert best_x is not None
    r = optimise(prob, starts=2)
    assert r.feasible and r.status == "Solve_Succeeded"
    x = np.array([r.design["R_front"], r.design["R_rear"]])
    cell = grid[1] - grid[0]
    assert np.all(np.abs(x - best_x) <= cell + 1e-9)
    assert r.objective <= best + 1e-9
    assert r.kkt_residual < 1e-6


def test_robust_design_holds_out_of_sample():
    """The chosen design, rebuilt with fresh samples (a different seed, 1000 of them)
    and evaluated by the Monte Carlo engine on RideAnalysis: each constraint's mean +
    k std stays below its limit within its sampling error (4 standard errors of the
    estimate, the standard error of mean + k std being about std sqrt((1 + k^2 / 2) / N))."""
    prob = DesignProblem(FOUR, n_samples=60, seed=5, travel_limit_m=0.016)
    r = optimise(prob, starts=1)
    assert r.feasible
    design = apply(prob, r.design)
    fresh = s.monte_carlo(ProbabilisticModel(design, prob.model.dispersions),
                          RideAnalysis("C", 20.0, freqs_hz=prob.freqs_hz), 1000, seed=99,
                          progress=False)
    k = prob.k
    for name in [f"travel_{c}" for c in CORNERS] + [f"tire_load_{c}" for c in CORNERS]:
        j = fresh.components.index(name)
        value = fresh.mean[0, j] + k * fresh.std[0, j]
        se = fresh.std[0, j] * np.sqrt((1 + k**2 / 2) / fresh.n_samples)
        limit = prob.travel_limit_m if name.startswith("travel") else prob.tire_load_limit
        assert value <= limit + 4 * se, (name, value, limit, se)
    a_w = fresh.components.index("a_w")
    assert fresh.mean[0, a_w] + k * fresh.std[0, a_w] == pytest.approx(r.objective, rel=0.05)


def test_an_infeasible_problem_is_reported_with_the_least_violating_design():
    prob = DesignProblem({"R_front": (2e3, 4e4), "R_rear": (2e3, 4e4)}, n_samples=8,
                         travel_limit_m=1e-4)
    r = optimise(prob, starts=2)
    assert not r.feasible
    assert all(v > 1e-4 for k, v in r.constraints.items() if k.startswith("travel"))
    # the least violation: the travels fall with damping, so the dampers at their upper bound
    assert r.design["R_front"] == pytest.approx(4e4, rel=1e-3)


@pytest.mark.parametrize("kwargs, message", [
    ({"bounds": {}}, "bounds must name at least one design variable"),
    ({"bounds": {"K_dd": (1, 2)}}, "unknown design variable 'K_dd'"),
    ({"bounds": {"K_front": (2e5, 1e5)}}, r"bounds of K_front are \(200000, 100000\) N/m"),
    ({"bounds": {"K_front": (-1.0, 1e5)}}, "0 <= lower < upper"),
    ({"bounds": {"K_front": "wide"}}, "they must be two numbers"),
    ({"bounds": FOUR, "n_samples": 1}, "n_samples is 1"),
    ({"bounds": FOUR, "travel_limit_m": -0.1}, "travel_limit_m is -0.1"),
    ({"bounds": FOUR, "cases": ()}, "cases must be a non-empty sequence"),
])
def test_bad_input_is_refused(kwargs, message):
    with pytest.raises(InputError, match=message):
        DesignProblem(**kwargs)
    with pytest.raises(InputError, match="weight is -1"):
        RoadCase("C", 20.0, weight=-1)


def test_design_command_writes_its_report_and_respects_user_files(tmp_path):
    from suspension import cli, outputs

    scenario = tmp_path / "design.toml"
    scenario.write_text("[design]\nvariables = { R_front = [2e3, 4e4], R_rear = [2e3, 4e4] }\n"
                        "samples = 8\nstarts = 1\ntravel_limit_m = 0.016\n"
                        "pareto = [0.24, 0.3]\n")
    out = tmp_path / "design.nc"
    assert cli.main(["design", "--config", str(scenario), "--out", str(out), "--plot"]) == 0
    text = (tmp_path / "design.md").read_text()
    assert "| robust |" in text and "95th percentiles" in text and "epsilon constraint" in text
    assert outputs.is_own_result(tmp_path / "design.md") and outputs.is_own_result(out)
    from test_study import check_tables

    assert check_tables(text) == 3
    # a second run replaces its own files; a user's markdown is refused
    assert cli.main(["design", "--config", str(scenario), "--out", str(out)]) == 0
    (tmp_path / "design.md").write_text("my notes\n")
    assert cli.main(["design", "--config", str(scenario), "--out", str(out)]) == 2
    assert (tmp_path / "design.md").read_text() == "my notes\n"


def test_scenario_design_table_is_checked():
    from suspension import config

    with pytest.raises(s.ConfigError, match=r"\[design\] variables is missing"):
        config.parse({"design": {"samples": 10}}).design_problem()
    with pytest.raises(s.ConfigError, match=r"\[design\]: unknown design variable 'K_dd'"):
        config.parse({"design": {"variables": {"K_dd": [1.0, 2.0]}}}).design_problem()
    sc = config.parse({"design": {"variables": {"K_front": [5e4, 4e5]},
                                  "cases": [["C", 20.0, 1.0], ["D", 10.0, 0.5]]}})
    prob = sc.design_problem()
    assert prob.names == ("K_front",) and len(prob.cases) == 2
