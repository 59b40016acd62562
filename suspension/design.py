"""Robust design: the springs and dampers to specify when the built parts scatter.

A design fixes the nominal suspension stiffness and damping per axle (left = right)
and, optionally, the anti-roll bars; the parts built to it scatter around it with the
probabilistic model's dispersions (each sampled parameter is the design's value times
the sample's ratio to the model's mean). For ISO 8608 road cases the ride measures of
:class:`~suspension.RideAnalysis` (comfort a_w, the RMS dynamic tire load over the
static one on every wheel, the RMS strut travel) are written as a CasADi graph over a
fixed set of common random samples (sample-average approximation): the frequency
responses by real 2d x 2d solves per frequency and sample, the wheelbase delays and
the two tracks, the integrals on the grid. The risk of a_w (mean + k std over the
samples, weighted over the road cases) is minimised subject to chance constraints
(mean + k std of each tire-load ratio and each travel below its limit), with exact
gradients by CasADi's algorithmic differentiation and IPOPT (``casadi.nlpsol``) from a
few starts. The deterministic variant optimises the nominal (mean) platform with the
same limits, for comparison.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from suspension.comfort import CORNERS, TRACK_WHEELS, check_ride_inputs, wk
from suspension.errors import InputError
from suspension.parameters import Parameters, show
from suspension.road import iso8608_psd
from suspension.stochastic import ProbabilisticModel

#: The design variables and the parameters each sets (left = right on an axle).
VARIABLES: dict[str, tuple[str, ...]] = {
    "K_front": ("K_dd", "K_di"), "K_rear": ("K_td", "K_ti"),
    "R_front": ("R_dd", "R_di"), "R_rear": ("R_td", "R_ti"),
    "K_arb_d": ("K_arb_d",), "K_arb_t": ("K_arb_t",),
}
#: CasADi's linear solver for the 14 x 14 frequency-response systems.
SOLVER = "qr"
UNITS = {"K_front": "N/m", "K_rear": "N/m", "R_front": "N s/m", "R_rear": "N s/m",
         "K_arb_d": "N m/rad", "K_arb_t": "N m/rad"}


@dataclass(frozen=True)
class RoadCase:
    """One drive: ISO 8608 class, speed (m/s) and its weight in the objective."""

    road_class: str
    speed_mps: float
    weight: float = 1.0

    def __post_init__(self) -> None:
        check_ride_inputs(self.road_class, self.speed_mps, (0.0, 0.0), None, 2.0)
        w = self.weight
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not math.isfinite(w) or w <= 0:
            raise InputError(f"weight is {show(w)}; it must be a finite number > 0")


@dataclass(frozen=True)
class DesignProblem:
    """A robust suspension design problem.

    Parameters
    ----------
    bounds : mapping of str to (float, float)
        The design variables (:data:`VARIABLES`) and their bounds, SI units.
    cases : sequence of RoadCase
        The road and speed cases, weighted in the objective.
    model : ProbabilisticModel
        The scatter of the built parts (default: the paper's, delta = 0.05 on V1-V16)
        and the platform the design changes (its mean).
    n_samples, seed : int
        The common random samples of the sample-average approximation.
    k : float
        The risk measure ``mean + k std`` of a_w and of every constrained measure
        (1.645: about the 95th percentile of a normal scatter).
    tire_load_limit : float, optional
        Limit of the RMS dynamic tire load over the static load, every wheel.
    travel_limit_m : float, optional
        Limit of the RMS strut travel, every corner, m.
    freqs_hz : array_like, optional
        The integration grid (default 0.3-80 Hz, 80 log-spaced points: a_w within
        0.05 % of the 2000-point grid of the ride measures, measured on the paper's
        platform).
    """

    bounds: Mapping[str, tuple[float, float]]
    cases: Sequence[RoadCase] = (RoadCase("C", 20.0),)
    model: ProbabilisticModel = field(default_factory=lambda: ProbabilisticModel.paper(0.05))
    n_samples: int = 500
    seed: int = 1
    k: float = 1.645
    tire_load_limit: float | None = 0.3
    travel_limit_m: float | None = 0.02
    freqs_hz: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.bounds, Mapping) or not self.bounds:
            raise InputError("bounds must name at least one design variable with its "
                             f"(lower, upper) bounds; variables are {', '.join(VARIABLES)}")
        clean = {}
        for name, b in self.bounds.items():
            if name not in VARIABLES:
                raise InputError(f"unknown design variable {show(name)}; design variables are "
                                 f"{', '.join(VARIABLES)}")
            try:
                lo, hi = (float(v) for v in b)
            except (TypeError, ValueError):
                raise InputError(f"bounds of {name} are {show(b)}; they must be two numbers "
                                 "(lower, upper)") from None
            if not (math.isfinite(lo) and math.isfinite(hi)) or not 0 <= lo < hi:
                raise InputError(f"bounds of {name} are ({lo:g}, {hi:g}) {UNITS[name]}; they "
                                 "must be finite with 0 <= lower < upper")
            clean[name] = (lo, hi)
        object.__setattr__(self, "bounds", clean)
        if isinstance(self.cases, RoadCase) or not self.cases:
            raise InputError("cases must be a non-empty sequence of RoadCase")
        if not all(isinstance(c, RoadCase) for c in self.cases):
            raise InputError("every case must be a RoadCase(road_class, speed_mps, weight)")
        if not isinstance(self.model, ProbabilisticModel):
            raise InputError(f"model is {show(self.model)}; it must be a ProbabilisticModel")
        if self.model.mean.has_seat:
            raise InputError("the design problem is the platform's (variant 'platform')")
        for name, v, ok in (("n_samples", self.n_samples, lambda x: x >= 2),
                            ("seed", self.seed, lambda x: x >= 0)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not ok(v):
                raise InputError(f"{name} is {show(v)}; it must be an integer "
                                 f"{'>= 2' if name == 'n_samples' else '>= 0'}")
        for name in ("k", "tire_load_limit", "travel_limit_m"):
            v = getattr(self, name)
            if v is None and name != "k":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or (v < 0 if name == "k" else v <= 0):
                raise InputError(f"{name} is {show(v)}; it must be a finite number "
                                 f"{'>= 0' if name == 'k' else '> 0'}")
        f = check_ride_inputs("C", 1.0, (0.0, 0.0),
                              np.geomspace(0.3, 80.0, 80) if self.freqs_hz is None
                              else self.freqs_hz, 2.0)[3]
        object.__setattr__(self, "freqs_hz", f)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.bounds)

    def constraint_names(self) -> tuple[str, ...]:
        out = []
        if self.tire_load_limit is not None:
            out += [f"tire_load_{c}" for c in CORNERS]
        if self.travel_limit_m is not None:
            out += [f"travel_{c}" for c in CORNERS]
        return tuple(out)


# -- the CasADi graph ------------------------------------------------------------

def _frequency_function(mean: Parameters):
    """``g(p, w, c, s) -> 9`` squared magnitudes of one frequency's ride responses
    summed over the two tracks (seat acceleration, 4 travels, 4 tire forces), with
    ``c, s = cos, sin`` of the wheelbase delay ``w tau``."""
    import casadi

    from suspension._generated import casadi_model
    from suspension.comfort import ride_outputs

    f = casadi_model.functions()
    n_p = len(mean.names)
    p = casadi.MX.sym("p", n_p)
    w = casadi.MX.sym("w")
    c = casadi.MX.sym("c")
    s = casadi.MX.sym("s")
    M, R, K = (f[name](p) for name in ("mass_matrix", "damping_matrix", "stiffness_matrix"))
    Kz, Rz = f["road_stiffness_matrix"](p), f["road_damping_matrix"](p)
    A = casadi.vertcat(casadi.horzcat(K - w**2 * M, -w * R), casadi.horzcat(w * R, K - w**2 * M))
    X = casadi.solve(A, casadi.vertcat(Kz, w * Rz), SOLVER)  # road force (Kz + i w Rz) z
    Hr, Hi = X[:7, :], X[7:, :]                       # (7, 4 inputs)
    L, _ = ride_outputs(mean, (0.0, 0.0))
    L = casadi.DM(L[0])
    Yr, Yi = casadi.mtimes(L, Hr), casadi.mtimes(L, Hi)   # (9, 4)
    names = mean.names
    Kn = [p[names.index(f"Kn_{k}")] for k in CORNERS]
    Rn = [p[names.index(f"Rn_{k}")] for k in CORNERS]
    rows_r, rows_i = [], []
    for r in range(9):
        rr, ii = Yr[r, :], Yi[r, :]
        if r == 0:  # acceleration: -w^2
            rr, ii = -w**2 * rr, -w**2 * ii
        elif r >= 5:  # tire force (Kn + i w Rn)(delta_kc + Y)
            k = r - 5
            e = casadi.DM.zeros(1, 4)
            e[k] = 1.0
            ar, ai = rr + e, ii
            rr, ii = Kn[k] * ar - w * Rn[k] * ai, Kn[k] * ai + w * Rn[k] * ar
        rows_r.append(rr)
        rows_i.append(ii)
    Yr, Yi = casadi.vertcat(*rows_r), casadi.vertcat(*rows_i)
    total = 0
    for front, rear in TRACK_WHEELS:  # T = Y_front + Y_rear exp(-i w tau)
        tr = Yr[:, front] + c * Yr[:, rear] + s * Yi[:, rear]
        ti = Yi[:, front] + c * Yi[:, rear] - s * Yr[:, rear]
        total = total + tr**2 + ti**2
    return casadi.Function("ride_frequency", [p, w, c, s], [total])


def _static_loads_function(mean: Parameters):
    """``h(p) -> 4`` static tire loads ``Kn (Ln - u_c)`` of ``K U_S = F``."""
    import casadi

    from suspension._generated import casadi_model

    f = casadi_model.functions()
    p = casadi.MX.sym("p", len(mean.names))
    U = casadi.solve(f["stiffness_matrix"](p), f["force_vector"](p, casadi.DM.zeros(15)))
    names = mean.names
    loads = [p[names.index(f"Kn_{c}")] * (p[names.index(f"Ln_{c}")] - U[k])
             for k, c in enumerate(CORNERS)]
    return casadi.Function("static_loads", [p], [casadi.vertcat(*loads)])


class _Graph:
    """The SAA measures of a problem as CasADi expressions of the scaled design z."""

    def __init__(self, problem: DesignProblem, robust: bool = True) -> None:
        import casadi

        self.problem = problem
        mean = problem.model.mean
        self.names = problem.names
        lo = np.array([problem.bounds[v][0] for v in self.names])
        hi = np.array([problem.bounds[v][1] for v in self.names])
        self.lo, self.hi = lo, hi
        if robust:
            samples = problem.model.sample(problem.n_samples, problem.seed)
            P = samples.as_array().T                     # (n_p, N)
        else:
            P = mean.as_array().T                        # (n_p, 1)
        N = P.shape[1]
        names = mean.names
        ratio = np.ones_like(P)  # each built part: the design's value times its scatter
        for v in self.names:
            for q in VARIABLES[v]:
                j = names.index(q)
                m = getattr(mean, q)
                ratio[j] = P[j] / m if m > 0 else 1.0
                P[j] = 0.0
        self.z = casadi.MX.sym("z", len(self.names))
        x = lo + (hi - lo) * self.z
        self.x = x
        Pm = casadi.DM(P)
        for i, v in enumerate(self.names):
            B = np.zeros_like(P)
            for q in VARIABLES[v]:
                B[names.index(q)] = ratio[names.index(q)]
            Pm = Pm + x[i] * casadi.DM(B)
        g = _frequency_function(mean)
        h = _static_loads_function(mean)
        f = problem.freqs_hz
        w = 2 * np.pi * f
        trap = np.zeros(f.size)
        d = np.diff(f)
        trap[:-1] += d / 2
        trap[1:] += d / 2
        wk2 = np.abs(wk(f)) ** 2
        x_front, x_rear = mean.e_d, -mean.e_t
        gm = g.map(f.size)
        per_case = []
        for case in problem.cases:
            tau = (x_front - x_rear) / case.speed_mps
            S = iso8608_psd(case.road_class, f / case.speed_mps, 2.0) / case.speed_mps
            weights = np.tile((trap * S)[None, :], (9, 1))
            weights[0] *= wk2
            # one sample: sum over frequencies of the weighted squared magnitudes
            ps = casadi.MX.sym("ps", len(names))
            contrib = gm(casadi.repmat(ps, 1, f.size), casadi.DM(w).T,
                         casadi.DM(np.cos(w * tau)).T, casadi.DM(np.sin(w * tau)).T)
            integ = casadi.sum2(contrib * casadi.DM(weights))       # (9, 1)
            one = casadi.Function("ride_sample", [ps], [integ])
            I = one.map(N, "thread", 2)(Pm)                          # (9, N)
            per_case.append((case, I))
        loads = h.map(N)(Pm)                                         # (4, N)
        self.N = N
        self.per_case = per_case
        self.loads = loads

    def measures(self):
        """a_w per sample (weighted over the road cases), and per road case the
        tire-load ratios (4, N) and the travels (4, N) (every case constrains)."""
        import casadi

        total_w = sum(c.weight for c, _ in self.per_case)
        a = 0
        out_tire, out_travel = [], []
        for case, I in self.per_case:
            a = a + case.weight / total_w * casadi.sqrt(I[0, :])
            out_tire.append(casadi.sqrt(I[5:9, :]) / self.loads)
            out_travel.append(casadi.sqrt(I[1:5, :]))
        return a, out_tire, out_travel


def _risk(y, k: float, N: int):
    import casadi

    m = casadi.sum2(y) / N
    if N == 1:
        return m
    var = casadi.sum2((y - casadi.repmat(m, 1, N)) ** 2) / (N - 1)
    return m + k * casadi.sqrt(var)


@dataclass(frozen=True)
class DesignResult:
    """The outcome of :func:`optimise`.

    Attributes
    ----------
    design : dict of str to float
        The best design found, SI units.
    objective : float
        ``mean + k std`` of a_w over the samples (the nominal a_w for the
        deterministic variant), m/s^2.
    constraints : dict of str to float
        Each constrained measure's ``mean + k std`` (nominal), with its limit in
        ``limits``.
    active : tuple of str
        Constraints at their limit (within 1e-6 relative) and variables at a bound.
    feasible : bool
        Whether every constraint holds (else: the least-violating design found).
    kkt_residual : float
        IPOPT's final dual infeasibility (the KKT stationarity residual, scaled
        variables).
    status : str
        IPOPT's return status of the best start.
    starts : int
    elapsed_s : float
    robust : bool
    """

    design: dict
    objective: float
    constraints: dict
    limits: dict
    active: tuple
    feasible: bool
    kkt_residual: float
    status: str
    starts: int
    elapsed_s: float
    robust: bool


def functions(problem: DesignProblem, robust: bool = True, derivatives: bool = True):
    """The SAA objective and constraints as a ``casadi.Function`` of the design (SI
    units) ``x -> (objective, constraints)``, with their Jacobians unless
    ``derivatives=False`` (for checks, grids and other optimisers)."""
    import casadi

    graph = _Graph(problem, robust)
    obj, g = _objective_constraints(graph)
    x = casadi.MX.sym("x", len(problem.names))
    z_of_x = (x - graph.lo) / (graph.hi - graph.lo)
    F = casadi.Function("design", [graph.z], [obj, g])
    xo, xg = F(z_of_x)
    if not derivatives:
        return casadi.Function("design_si", [x], [xo, xg], ["x"], ["objective", "constraints"])
    return casadi.Function("design_si", [x], [xo, xg, casadi.jacobian(xo, x),
                                               casadi.jacobian(xg, x)],
                           ["x"], ["objective", "constraints", "d_objective", "d_constraints"])


def _objective_constraints(graph: _Graph):
    import casadi

    problem = graph.problem
    a, tires, travels = graph.measures()
    obj = _risk(a, problem.k, graph.N)
    g = []  # per road case: the four tire-load ratios, then the four travels
    for tire, travel in zip(tires, travels):
        if problem.tire_load_limit is not None:
            g += [_risk(tire[i, :], problem.k, graph.N) for i in range(4)]
        if problem.travel_limit_m is not None:
            g += [_risk(travel[i, :], problem.k, graph.N) for i in range(4)]
    return obj, (casadi.vertcat(*g) if g else casadi.MX.zeros(0, 1))


def _limits(problem: DesignProblem) -> np.ndarray:
    """The constraints' limits, in the order of the constraints (per road case)."""
    per = []
    if problem.tire_load_limit is not None:
        per += [problem.tire_load_limit] * 4
    if problem.travel_limit_m is not None:
        per += [problem.travel_limit_m] * 4
    return np.array([v for _ in problem.cases for v in per])


def optimise(problem: DesignProblem, robust: bool = True, starts: int = 3,
             seed: int = 0, tol: float = 1e-8) -> DesignResult:
    """Minimise the risk of a_w subject to the chance constraints (see the module doc).

    ``starts`` IPOPT runs from the bounds' centre and from random points inside them
    (``seed``); the best feasible result is returned, or, if none is feasible, the
    least-violating one (``feasible=False``), never an exception for an infeasible
    problem.
    """
    import casadi

    if isinstance(starts, bool) or not isinstance(starts, int) or starts < 1:
        raise InputError(f"starts is {show(starts)}; it must be an integer >= 1")
    t0 = time.perf_counter()
    graph = _Graph(problem, robust)
    obj, g = _objective_constraints(graph)
    limits = _limits(problem)
    n_g = int(g.shape[0])
    # scaled problem: the variables to [0, 1] by their bounds, each constraint by its limit
    nlp = {"x": graph.z, "f": obj, "g": (g / casadi.DM(limits) if n_g else g)}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.tol": tol,
            "ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": 200,
            "ipopt.sb": "yes"}
    solver = casadi.nlpsol("design", "ipopt", nlp, opts)
    rng = np.random.default_rng(seed)
    points = [np.full(len(problem.names), 0.5)] + [rng.uniform(0.05, 0.95, len(problem.names))
                                                   for _ in range(starts - 1)]
    best = None
    for z0 in points:
        sol = solver(x0=z0, lbx=0.0, ubx=1.0, lbg=-np.inf, ubg=1.0 if n_g else [])
        stats = solver.stats()
        z = np.array(sol["x"]).ravel()
        gv = np.array(sol["g"]).ravel() * (limits if n_g else 1.0)
        violation = float(np.max(np.maximum(gv / limits - 1.0, 0.0))) if n_g else 0.0
        f = float(sol["f"])
        dual = float(stats.get("iterations", {}).get("inf_du", [np.nan])[-1]) if isinstance(
            stats.get("iterations"), dict) else float("nan")
        key = (violation > 1e-6, violation if violation > 1e-6 else f)
        if best is None or key < best[0]:
            best = (key, z, f, gv, violation, stats.get("return_status", "?"), dual)
    _, z, f, gv, violation, status, dual = best
    x = graph.lo + (graph.hi - graph.lo) * z
    names_g = _constraint_labels(problem)
    active = [n for n, v, lim in zip(names_g, gv, limits) if abs(v / lim - 1) < 1e-6]
    active += [f"{v} at its {'lower' if zi < 1e-6 else 'upper'} bound"
               for v, zi in zip(problem.names, z) if zi < 1e-6 or zi > 1 - 1e-6]
    return DesignResult(design=dict(zip(problem.names, map(float, x))), objective=f,
                        constraints=dict(zip(names_g, map(float, gv))),
                        limits=dict(zip(names_g, map(float, limits))), active=tuple(active),
                        feasible=violation <= 1e-6, kkt_residual=dual, status=str(status),
                        starts=starts, elapsed_s=time.perf_counter() - t0, robust=robust)


def apply(problem: DesignProblem, design: Mapping[str, float]) -> Parameters:
    """The mean platform with a design's values."""
    changes = {}
    for v, value in design.items():
        for q in VARIABLES[v]:
            changes[q] = float(value)
    return problem.model.mean.replace(**changes)


def pareto(problem: DesignProblem, tire_load_limits: Sequence[float], starts: int = 2) -> dict:
    """The comfort / road-holding trade-off by an epsilon-constraint sweep: for each
    limit of the tire-load ratio, the robust and the deterministic optimum; each
    deterministic design is also rated on the robust problem's samples, so that both
    fronts are read at the same risk (mean + k std). Returns arrays by name."""
    import dataclasses

    limits = [float(v) for v in tire_load_limits]
    if not limits or any(not (math.isfinite(v) and v > 0) for v in limits):
        raise InputError(f"tire_load_limits are {show(tire_load_limits)}; they must be "
                         "finite numbers > 0")
    robust_f = functions(problem, robust=True)
    out = {key: [] for key in ("limit", "robust_a_w", "robust_tire", "robust_feasible",
                               "deterministic_a_w", "deterministic_tire",
                               "deterministic_feasible")}
    designs = {"robust": [], "deterministic": []}
    for lim in limits:
        sub = dataclasses.replace(problem, tire_load_limit=lim)
        for kind in ("robust", "deterministic"):
            r = optimise(sub, robust=kind == "robust", starts=starts)
            x = np.array([r.design[v] for v in problem.names])
            o, g, _, _ = robust_f(x)
            g = np.array(g).ravel()
            tires = [v for name, v in zip(_constraint_labels(problem), g)
                     if name.startswith("tire_load")]
            out[f"{kind}_a_w"].append(float(o))
            out[f"{kind}_tire"].append(max(tires) if tires else float("nan"))
            out[f"{kind}_feasible"].append(r.feasible)
            designs[kind].append([r.design[v] for v in problem.names])
        out["limit"].append(lim)
    res = {k: np.array(v) for k, v in out.items()}
    res.update({f"{k}_design": np.array(v) for k, v in designs.items()})
    return res


def _constraint_labels(problem: DesignProblem) -> list[str]:
    return [f"{n}@{c.road_class}{c.speed_mps:g}" for c in problem.cases
            for n in problem.constraint_names()]


def rate(problem: DesignProblem, designs: Mapping[str, Mapping[str, float]],
         n_samples: int = 1000, seed: int = 12345, q: float = 95.0) -> dict:
    """Each design rebuilt with fresh samples (``seed``, not the design's) and run
    through the Monte Carlo engine on :class:`~suspension.RideAnalysis` (the first road
    case): the ``q``-th percentiles of a_w and of the worst wheel's tire-load ratio, and
    the largest travel's, by name of design."""
    from suspension.montecarlo import monte_carlo
    from suspension.ride import RideAnalysis

    case = problem.cases[0]
    ride = RideAnalysis(case.road_class, case.speed_mps, freqs_hz=problem.freqs_hz)
    out = {}
    for name, design in designs.items():
        mean = apply(problem, design)
        r = monte_carlo(ProbabilisticModel(mean, problem.model.dispersions), ride, n_samples,
                        seed, keep_responses=True, progress=False)
        y = np.asarray(r.responses)[:, 0, :]
        comp = r.components
        tire = y[:, [comp.index(f"tire_load_{c}") for c in CORNERS]].max(axis=1)
        travel = y[:, [comp.index(f"travel_{c}") for c in CORNERS]].max(axis=1)
        out[name] = {"a_w": float(np.percentile(y[:, comp.index("a_w")], q)),
                     "tire_load": float(np.percentile(tire, q)),
                     "travel_m": float(np.percentile(travel, q)), "n_samples": n_samples,
                     "seed": seed}
    return out


def report(problem: DesignProblem, robust: DesignResult, deterministic: DesignResult,
           ratings: dict, front: dict | None = None) -> tuple[str, Any]:
    """The design study as markdown and as an ``xarray.Dataset`` (for NetCDF)."""
    import xarray as xr

    def row(r: DesignResult) -> str:
        return " | ".join(f"{r.design[v]:.5g}" for v in problem.names)

    case = problem.cases[0]
    lines = ["# Robust suspension design", "",
             f"Design variables {', '.join(f'{v} in [{lo:g}, {hi:g}] {UNITS[v]}' for v, (lo, hi) in problem.bounds.items())}; "
             f"road cases {', '.join(f'{c.road_class} at {c.speed_mps:g} m/s (weight {c.weight:g})' for c in problem.cases)}; "
             f"the built parts scatter with the model's dispersions ({problem.model.attrs()['dispersions'] or 'none'}); "
             f"{problem.n_samples} common samples (seed {problem.seed}); risk = mean + {problem.k:g} std. "
             f"Constraints: RMS dynamic / static tire load <= {problem.tire_load_limit}, RMS travel <= "
             f"{problem.travel_limit_m} m, every wheel, as mean + {problem.k:g} std over the scatter "
             "(robust) or at the nominal (deterministic).", "",
             "| design | " + " | ".join(f"{v} ({UNITS[v]})" for v in problem.names)
             + " | objective (m/s^2) | feasible | active | KKT residual | IPOPT |",
             "|---|" + "---|" * (len(problem.names) + 5)]
    for name, r in (("robust", robust), ("deterministic", deterministic)):
        lines.append(f"| {name} | {row(r)} | {r.objective:.4f} | {r.feasible} | "
                     f"{', '.join(r.active) or 'none'} | {r.kkt_residual:.1e} | {r.status} |")
    q = ratings
    lines += ["", f"Out of sample: each design rebuilt with {q['robust']['n_samples']} fresh samples "
              f"(seed {q['robust']['seed']}) and run through the Monte Carlo engine "
              f"(RideAnalysis, class {case.road_class} at {case.speed_mps:g} m/s); 95th percentiles:", "",
              "| design | a_w (m/s^2) | worst tire load / static | largest travel (m) |",
              "|---|---|---|---|"]
    for name, v in q.items():
        lines.append(f"| {name} | {v['a_w']:.4f} | {v['tire_load']:.4f} | {v['travel_m']:.5f} |")
    r95, d95 = q["robust"], q["deterministic"]
    buys = [f"At the 95th percentile the robust design's largest travel is {1000 * r95['travel_m']:.1f} mm "
            f"against {1000 * d95['travel_m']:.1f} mm for the deterministic design"
            + (f" (limit {1000 * problem.travel_limit_m:g} mm)" if problem.travel_limit_m else "")
            + f", its worst tire load {r95['tire_load']:.3f} against {d95['tire_load']:.3f}, for an "
            f"a_w of {r95['a_w']:.4f} against {d95['a_w']:.4f} m/s^2"]
    if "paper" in q:
        buys.append(f"against the paper's nominal platform ({q['paper']['a_w']:.4f} m/s^2, "
                    f"{q['paper']['tire_load']:.3f}, {1000 * q['paper']['travel_m']:.1f} mm) it "
                    f"changes a_w by {100 * (r95['a_w'] / q['paper']['a_w'] - 1):+.0f} %")
    lines += ["", "; ".join(buys) + ".", ""]
    per_variable = {"comment": "unit: variable_units"}
    data = {"robust_design": (("variable",), [robust.design[v] for v in problem.names],
                              {"long_name": "robust optimum of each design variable",
                               **per_variable}),
            "deterministic_design": (("variable",), [deterministic.design[v] for v in problem.names],
                                     {"long_name": "deterministic optimum of each design "
                                                   "variable", **per_variable})}
    coords = {"variable": list(problem.names),
              "variable_units": ("variable", [UNITS[v] for v in problem.names],
                                 {"long_name": "unit of each design variable"})}
    if front is not None:
        lines += ["## Comfort against road holding (epsilon constraint on the tire load)", "",
                  "| tire-load limit | robust risk of a_w | its worst tire-load risk | deterministic "
                  "design's risk of a_w | its worst tire-load risk |", "|---|---|---|---|---|"]
        for j, lim in enumerate(front["limit"]):
            def cell(kind, key):
                v = front[f"{kind}_{key}"][j]
                return f"{v:.4f}" + ("" if front[f"{kind}_feasible"][j] else " (infeasible)")
            lines.append(f"| {lim:g} | {cell('robust', 'a_w')} | {cell('robust', 'tire')} | "
                         f"{cell('deterministic', 'a_w')} | {cell('deterministic', 'tire')} |")
        lines += ["", "Both fronts are read at the same risk (mean + k std on the robust "
                  "problem's samples); a deterministic design meets its limit only at the "
                  "nominal.", ""]
        coords["limit"] = ("limit", front["limit"], {
            "long_name": "limit on the worst tire-load risk (epsilon constraint)", "units": "1"})
        for key, long_name, units in (
                ("a_w", "risk (mean + k std) of the weighted seat acceleration a_w", "m/s^2"),
                ("tire", "worst risk (mean + k std) of the RMS dynamic / static tire load",
                 "1")):
            for kind in ("robust", "deterministic"):
                data[f"pareto_{kind}_{key}"] = (("limit",), front[f"{kind}_{key}"],
                                                {"long_name": f"{kind} design's {long_name}",
                                                 "units": units})
        for kind in ("robust", "deterministic"):
            data[f"pareto_{kind}_design"] = (("limit", "variable"), front[f"{kind}_design"],
                                             {"long_name": f"{kind} design at each limit",
                                              **per_variable})
    attrs = {"title": "robust design of the suspension: optimum, deterministic optimum"
                      + (" and Pareto fronts" if front is not None else ""),
             "n_samples": problem.n_samples, "seed": problem.seed, "k": problem.k,
             "robust_objective": robust.objective, "deterministic_objective": deterministic.objective,
             "robust_feasible": int(robust.feasible), "kkt_residual": robust.kkt_residual,
             "cases": "; ".join(f"{c.road_class} {c.speed_mps:g} m/s x{c.weight:g}" for c in problem.cases)}
    return "\n".join(lines) + "\n", xr.Dataset(data, coords=coords, attrs=attrs)


__all__ = ["DesignProblem", "DesignResult", "RoadCase", "VARIABLES", "apply", "functions",
           "optimise", "pareto", "rate", "report"]
