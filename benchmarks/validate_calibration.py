"""The calibration against truth it does not share: coverage and bias over replications.

    python benchmarks/validate_calibration.py [--replications 50] [--seed 1]

The measurements come from an independently written 7-DOF platform (below: M, R, K
and the road input assembled from each spring's and damper's kinematics, not the
generated code) with 1 % complex relative noise, ``Hm = H (1 + 0.01 (e1 + i e2))``,
``e1, e2 ~ N(0, 1)``: four posts, the four hubs and three plate points, accelerations.

* one vehicle: a fixed truth (tire stiffness, tire damping and suspension damping of
  every corner, 12 free parameters, away from the paper's values), a new noise draw
  per replication; coverage of the 95 % linearised and profile intervals, bias in
  units of the standard error;
* a fleet: per replication a new fleet of ``--vehicles`` (12) drawn from Gamma laws
  (Kn delta 0.05, Rn 0.10, R 0.08 about the paper's means), each measured with new
  noise; coverage of the fleet means' 95 % (studentised bootstrap) and deltas' 95 %
  (adjusted profile likelihood; and the bootstrap's, for comparison) intervals, bias
  ("bias/SE": the mean error over the replications in units of the mean reported
  standard error; "(MC se)": that figure's own Monte Carlo standard error).

It prints each figure with its binomial standard error. ``tests/test_calibration.py``
runs a small version of both.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from suspension.measured.rig import FRFRecord, NodeMap, VehicleMeasurement

CORNERS = ("dd", "di", "td", "ti")
#: The plate points measured (node -> x, y in m from the CG; x forward, y left).
SENSORS = {21: (0.6, 0.5), 22: (-0.9, -0.6), 23: (0.2, -0.8)}
#: The free parameters: tire stiffness, tire damping, suspension damping, every corner.
FREE = tuple(f"{s}_{c}" for s in ("Kn", "Rn", "R") for c in CORNERS)
#: The fleet's scatter (delta of Eq. 10) by kind.
FLEET_DELTA = {"Kn": 0.05, "Rn": 0.10, "R": 0.08}
NOISE = 0.01


def paper_values() -> dict[str, float]:
    """The paper's Sec. 4 platform, typed in from the paper (not from the package)."""
    v = {}
    for c in CORNERS:
        v.update({f"M_{c}": 350.0, f"K_{c}": 157913.0, f"Kn_{c}": 1.207e6, f"R_{c}": 12566.0,
                  f"Rn_{c}": 16500.0, f"b_{c}": 1.0})
    v.update({"M_s": 16000.0, "I_xx": 10000.0, "I_yy": 16000.0, "e_d": 0.8, "e_t": 1.2})
    return v


def independent_matrices(v: dict[str, float]):
    """M, R, K (7 x 7) and the road input Kz, Rz (7 x 4) of the platform, assembled from
    the elements: strut c between hub c and the plate point above it, whose vertical
    motion is ``u_ss + y_c phi_xx - x_c phi_yy`` (ISO 8855, corner dd at
    ``(e_d, -b_dd)``); tire c between hub c and the road under it. DOFs
    ``u_dd, u_di, u_td, u_ti, u_ss, phi_xx, phi_yy``."""
    M = np.diag([v["M_dd"], v["M_di"], v["M_td"], v["M_ti"], v["M_s"], v["I_xx"], v["I_yy"]])
    K = np.zeros((7, 7))
    R = np.zeros((7, 7))
    Kz = np.zeros((7, 4))
    Rz = np.zeros((7, 4))
    for j, c in enumerate(CORNERS):
        x = v["e_d"] if c[0] == "d" else -v["e_t"]
        y = -v[f"b_{c}"] if c[1] == "d" else v[f"b_{c}"]
        a = np.zeros(7)  # strut elongation rate per DOF: hub minus plate point
        a[j], a[4], a[5], a[6] = 1.0, -1.0, -y, x
        K += v[f"K_{c}"] * np.outer(a, a)
        R += v[f"R_{c}"] * np.outer(a, a)
        K[j, j] += v[f"Kn_{c}"]
        R[j, j] += v[f"Rn_{c}"]
        Kz[j, j] = v[f"Kn_{c}"]  # tire force on the hub: Kn (z - u) + Rn (z' - u')
        Rz[j, j] = v[f"Rn_{c}"]
    return M, R, K, Kz, Rz


def independent_rig_frf(v: dict[str, float], freqs_hz: np.ndarray,
                        sensors: dict[int, tuple[float, float]] = SENSORS) -> dict:
    """Acceleration FRFs (m/s^2 per m of post displacement), keyed by (node, post):
    hubs 11-14 and the plate points ``sensors`` to posts 1-4, one complex solve per
    frequency."""
    M, R, K, Kz, Rz = independent_matrices(v)
    rows = {11 + j: np.eye(7)[j] for j in range(4)}
    for node, (x, y) in sensors.items():
        rows[node] = np.array([0, 0, 0, 0, 1.0, y, -x])
    out = {key: np.empty(freqs_hz.size, complex) for key in
           ((n, post) for n in rows for post in range(1, 5))}
    for k, f in enumerate(freqs_hz):
        w = 2 * math.pi * f
        X = np.linalg.solve(K - w * w * M + 1j * w * R, Kz + 1j * w * Rz)
        for node, c in rows.items():
            Y = -w * w * (c @ X)
            for post in range(1, 5):
                out[node, post][k] = Y[post - 1]
    return out


def synthetic_measurement(v: dict[str, float], name: str, freqs_hz: np.ndarray,
                          rng: np.random.Generator, noise: float = NOISE,
                          sensors: dict[int, tuple[float, float]] = SENSORS) -> VehicleMeasurement:
    """The rig's measurement of platform ``v`` with complex relative noise."""
    H = independent_rig_frf(v, freqs_hz, sensors)
    records = []
    for i, ((node, post), h) in enumerate(sorted(H.items()), start=1):
        e = rng.standard_normal((2, h.size))
        records.append(FRFRecord(node, post, "acceleration", freqs_hz,
                                 h * (1 + noise * (e[0] + 1j * e[1])), f"record {i}"))
    return VehicleMeasurement(name, tuple(records))


def draw_fleet(n: int, rng: np.random.Generator, deltas: dict[str, float] = FLEET_DELTA):
    """``n`` vehicles' values: the free parameters drawn from Gamma laws about the
    paper's means (shape 1/delta^2, scale mean delta^2), the rest the paper's."""
    base = paper_values()
    fleet = []
    for _ in range(n):
        v = dict(base)
        for name in FREE:
            d = deltas[name.split("_")[0]]
            v[name] = rng.gamma(1 / d**2, base[name] * d**2)
        fleet.append(v)
    return fleet


#: The single vehicle's truth: every free parameter moved from the paper's value.
VEHICLE_TRUTH_FACTORS = {"Kn_dd": 1.06, "Kn_di": 0.95, "Kn_td": 1.03, "Kn_ti": 0.92,
                         "Rn_dd": 0.85, "Rn_di": 1.12, "Rn_td": 1.2, "Rn_ti": 0.9,
                         "R_dd": 1.1, "R_di": 0.93, "R_td": 0.88, "R_ti": 1.15}
FREQS_HZ = np.geomspace(0.5, 25.0, 60)


def _base():
    from suspension import Parameters

    return Parameters.paper()


def vehicle_study(replications: int, seed: int = 1, profile: bool = True) -> dict:
    """Coverage and bias of one vehicle's intervals over noise replications."""
    from suspension.calibration.estimate import fit_vehicle

    truth = paper_values()
    truth.update({k: truth[k] * f for k, f in VEHICLE_TRUTH_FACTORS.items()})
    t_true = np.log([truth[n] for n in FREE])
    rng = np.random.default_rng(seed)
    nodes = NodeMap(SENSORS)
    est, se, cover_lin, cover_prof, differs, times = [], [], [], [], [], []
    for r in range(replications):
        m = synthetic_measurement(truth, f"rep{r}", FREQS_HZ, rng)
        t0 = time.perf_counter()
        fit = fit_vehicle(m, _base(), FREE, nodes, profile=profile)
        times.append(time.perf_counter() - t0)
        est.append(np.log(fit.estimate))
        se.append(fit.se_log)
        lo, hi = np.log(fit.ci_linear).T
        cover_lin.append((lo <= t_true) & (t_true <= hi))
        if profile:
            lo, hi = np.log(fit.ci_profile).T
            cover_prof.append((lo <= t_true) & (t_true <= hi))
            differs.append(fit.profile_differs)
    est, se = np.array(est), np.array(se)
    out = {"names": FREE, "coverage_linear": np.mean(cover_lin, axis=0),
           "bias_in_se": (est.mean(axis=0) - t_true) / se.mean(axis=0),
           "bias_mc_se": est.std(axis=0, ddof=1) / math.sqrt(replications) / se.mean(axis=0),
           "se_ratio": est.std(axis=0, ddof=1) / se.mean(axis=0),
           "relative_se": se.mean(axis=0), "seconds_per_fit": float(np.mean(times)),
           "replications": replications}
    if profile:
        out["coverage_profile"] = np.mean(cover_prof, axis=0)
        out["profile_differs"] = np.mean(differs, axis=0)
    return out


def fleet_study(replications: int, seed: int = 1, n_vehicles: int = 12,
                n_bootstrap: int = 999) -> dict:
    """Coverage and bias of the fleet laws' intervals over fleet replications."""
    from suspension.calibration.estimate import fit_fleet

    base = paper_values()
    mean_true = np.array([base[n] for n in FREE])
    delta_true = np.array([FLEET_DELTA[n.split("_")[0]] for n in FREE])
    rng = np.random.default_rng(seed)
    nodes = NodeMap(SENSORS)
    rows = []
    t_all = time.perf_counter()
    for r in range(replications):
        fleet = draw_fleet(n_vehicles, rng)
        ms = [synthetic_measurement(v, f"veh{i:02d}", FREQS_HZ, rng) for i, v in enumerate(fleet)]
        fit = fit_fleet(ms, _base(), FREE, nodes, profile=False, n_bootstrap=n_bootstrap,
                        seed=seed + r)
        parts = np.array([[v[n] for n in FREE] for v in fleet])
        rows.append({
            "mean": fit.mean, "delta": fit.delta,
            "cover_mean": (fit.ci_mean[:, 0] <= mean_true) & (mean_true <= fit.ci_mean[:, 1]),
            "cover_delta": (fit.ci_delta[:, 0] <= delta_true) & (delta_true <= fit.ci_delta[:, 1]),
            "cover_delta_boot": ((fit.ci_delta_bootstrap[:, 0] <= delta_true)
                                 & (delta_true <= fit.ci_delta_bootstrap[:, 1])),
            "mean_error_fleet": np.max(np.abs(fit.mean / parts.mean(axis=0) - 1)),
            "half_mean": np.diff(np.log(fit.ci_mean), axis=1)[:, 0] / 2 / 1.96,
            "half_delta": np.diff(fit.ci_delta, axis=1)[:, 0] / 2 / 1.96,
            "kn_error": np.max(np.abs(fit.estimates[:, :4] / parts[:, :4] - 1)),
        })
    elapsed = time.perf_counter() - t_all
    stack = {k: np.array([row[k] for row in rows]) for k in rows[0]}
    log_mean_err = np.log(stack["mean"]) - np.log(mean_true)
    delta_err = stack["delta"] - delta_true
    return {"names": FREE, "replications": replications,
            "coverage_mean": stack["cover_mean"].mean(axis=0),
            "coverage_delta": stack["cover_delta"].mean(axis=0),
            "coverage_delta_bootstrap": stack["cover_delta_boot"].mean(axis=0),
            "worst_mean_error_vs_fleet": float(stack["mean_error_fleet"].max()),
            "bias_mean_in_se": log_mean_err.mean(axis=0) / stack["half_mean"].mean(axis=0),
            "bias_delta_in_se": delta_err.mean(axis=0) / stack["half_delta"].mean(axis=0),
            "bias_delta_mc_se": delta_err.std(axis=0, ddof=1) / math.sqrt(replications)
            / stack["half_delta"].mean(axis=0),
            "delta_mean_estimate": stack["delta"].mean(axis=0),
            "worst_kn_error": float(stack["kn_error"].max()),
            "seconds_per_fleet": elapsed / replications}


def _binomial_se(p: float, n: int) -> float:
    return math.sqrt(max(p * (1 - p), 0.95 * 0.05) / n)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replications", type=int, default=50)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--vehicles", type=int, default=12)
    ap.add_argument("--bootstrap", type=int, default=999)
    ap.add_argument("--skip-vehicle", action="store_true")
    ap.add_argument("--skip-fleet", action="store_true")
    args = ap.parse_args()
    R = args.replications
    if not args.skip_vehicle:
        t0 = time.perf_counter()
        v = vehicle_study(R, args.seed)
        print(f"one vehicle, {R} replications ({time.perf_counter() - t0:.0f} s, "
              f"{v['seconds_per_fit']:.2f} s per fit with profiles):")
        print(f"  {'parameter':9s} {'cover lin':>9s} {'cover prof':>10s} {'bias/SE':>8s} "
              f"{'(MC se)':>8s} {'sd/SE':>6s} {'rel SE':>7s} {'differ':>6s}")
        for j, n in enumerate(v["names"]):
            print(f"  {n:9s} {v['coverage_linear'][j]:9.2f} {v['coverage_profile'][j]:10.2f} "
                  f"{v['bias_in_se'][j]:8.3f} {v['bias_mc_se'][j]:8.3f} {v['se_ratio'][j]:6.2f} "
                  f"{v['relative_se'][j]:7.4f} {v['profile_differs'][j]:6.2f}")
        allc = np.concatenate([v["coverage_linear"], v["coverage_profile"]])
        print(f"  lowest coverage {allc.min():.2f} (binomial se at 0.95: "
              f"{_binomial_se(0.95, R):.3f}); largest |bias|/SE "
              f"{np.abs(v['bias_in_se']).max():.3f}")
    if not args.skip_fleet:
        t0 = time.perf_counter()
        f = fleet_study(R, args.seed, args.vehicles, args.bootstrap)
        print(f"fleet of {args.vehicles}, {R} replications ({time.perf_counter() - t0:.0f} s, "
              f"{f['seconds_per_fleet']:.1f} s per fleet):")
        print(f"  {'parameter':9s} {'cover mean':>10s} {'cover delta':>11s} {'(bootstrap)':>11s} "
              f"{'bias mu/SE':>10s} {'bias d/SE':>9s} {'(MC se)':>8s} {'mean delta':>10s}")
        for j, n in enumerate(f["names"]):
            print(f"  {n:9s} {f['coverage_mean'][j]:10.2f} {f['coverage_delta'][j]:11.2f} "
                  f"{f['coverage_delta_bootstrap'][j]:11.2f} "
                  f"{f['bias_mean_in_se'][j]:10.3f} {f['bias_delta_in_se'][j]:9.3f} "
                  f"{f['bias_delta_mc_se'][j]:8.3f} {f['delta_mean_estimate'][j]:10.4f}")
        print(f"  pooled coverage: means {f['coverage_mean'].mean():.3f}, deltas "
              f"{f['coverage_delta'].mean():.3f} (bootstrap's "
              f"{f['coverage_delta_bootstrap'].mean():.3f}); worst tire-stiffness error of a "
              f"vehicle {100 * f['worst_kn_error']:.2f} %; worst fleet mean against the fleet's "
              f"parts' mean {100 * f['worst_mean_error_vs_fleet']:.2f} %")


if __name__ == "__main__":
    main()
