"""Monte Carlo and Sobol' results of the existing analyses, saved for a bit-for-bit
comparison across a refactor (not a timing).

    git worktree add /tmp/before HEAD~1
    (cd /tmp/before && PYTHONPATH=. python /path/to/benchmarks/results_fingerprint.py before.npz)
    python benchmarks/results_fingerprint.py after.npz --compare before.npz
"""
import argparse

import numpy as np

import suspension as s
from suspension.sensitivity.quantities import Quantities
from suspension.sensitivity.sobol import sobol_indices


def fingerprint() -> dict[str, np.ndarray]:
    out = {}
    m = s.ProbabilisticModel.paper(0.1)
    cases = {
        "frf": s.FrequencyAnalysis(np.geomspace(0.1, 30, 120)),
        "frf_road": s.FrequencyAnalysis(np.geomspace(0.5, 20, 60), road={"z0_dd": 1.0}, load=None, output="acceleration"),
        "transient": s.TransientAnalysis(np.linspace(0, 2, 401), conv_window=(0.5, 1.5)),
        "transient_static": s.TransientAnalysis(np.linspace(0, 1, 201), U0="static", loads={"F_dd": 100.0}),
        "modal": s.ModalAnalysis(),
    }
    for name, a in cases.items():
        for sampler in ("mc", "lhs", "sobol"):
            for keep in (False, True):
                r = s.monte_carlo(m, a, 700, seed=5, sampler=sampler, keep_responses=keep, batch_size=500)
                for f in ("mean", "std", "min", "max", "percentiles", "band_low", "band_high", "conv", "samples", "nominal"):
                    out[f"{name}/{sampler}/{keep}/{f}"] = getattr(r, f)
                if keep:
                    out[f"{name}/{sampler}/{keep}/responses"] = np.asarray(r.responses)
    r = s.monte_carlo(m, cases["frf"], 40 * 250, seed=1, stop_rtol=2e-3)
    out["stop/n"] = np.array(r.n_samples); out["stop/mean"] = r.mean; out["stop/pct"] = r.percentiles
    q = Quantities(["peak:u_dd", "rms:u_ss", "frequency:1", "peak_frequency:u_ss", "frf:u_dd", "transient_peak:u_ss"],
                   freqs_hz=np.geomspace(0.1, 30, 100), t=np.linspace(0, 2, 201))
    sb = sobol_indices(s.ProbabilisticModel.paper(0.05), q, n_base=64, seed=3, bootstrap=50)
    for name, ix in sb.indices.items():
        for f in ("S1", "S1_conf", "ST", "ST_conf"):
            out[f"sobol/{name}/{f}"] = getattr(ix, f)

    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="where to save the arrays (.npz)")
    ap.add_argument("--compare", metavar="NPZ", help="compare bit for bit with this file")
    args = ap.parse_args()
    out = fingerprint()
    np.savez(args.out, **out)
    print(f"{len(out)} arrays saved to {args.out}")
    if args.compare:
        ref = np.load(args.compare)
        missing = set(ref) ^ set(out)
        differ = [k for k in ref if k in out and ref[k].tobytes() != np.asarray(out[k]).tobytes()]
        print(f"{len(ref)} arrays compared: {len(differ)} differ, {len(missing)} missing "
              f"{sorted(differ)[:5]} {sorted(missing)[:5]}")
        raise SystemExit(1 if differ or missing else 0)


if __name__ == "__main__":
    main()
