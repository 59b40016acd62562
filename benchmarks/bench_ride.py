"""Ride measures through the Monte Carlo engine, side by side with the FRF Monte Carlo
on the same frequency grid, and the engine's overhead over the bare evaluation.

    python benchmarks/bench_ride.py [--samples 10000] [--freqs 400] [--repeat 5]

Rows (medians of --repeat runs, in one process):
1. RideAnalysis Monte Carlo (10^4 samples by default): all 13 measures, exact
   percentiles off (histograms), 1000-sample batches (the fused kernel when Numba is
   installed, else the NumPy spectra);
2. FrequencyAnalysis Monte Carlo on the same grid, the paper's load case;
3. the bare batched evaluation of the same ride batches (sampling + evaluate, no
   statistics), to give the engine's overhead;
4. the ride measures the way a user would write them without RideAnalysis: four
   frf() calls per batch, one per wheel input.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import suspension as s
from suspension.ride.comfort import CORNERS, wk
from suspension.solvers.frf import frf
from suspension.ride.road import TRACK, iso8608_psd
from suspension.uncertainty.parametric import BLOCK


def _median(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def _four_frf_calls(params, f, v):
    """Seat a_w from four separate frf() calls (what the package did before road_frf)."""
    w = 2 * np.pi * f
    S_z = iso8608_psd("C", f / v) / v
    tracks = [0, 0]
    for c in CORNERS:
        H = frf(params, f, road={f"z0_{c}": 1.0}, load=None).H
        seat = -(w**2) * H[..., 4]
        x_c = np.asarray(params.corner_xy(c)[0])[..., None]
        tracks[TRACK[c]] = tracks[TRACK[c]] + seat * np.exp(1j * w * x_c / v)
    S = (np.abs(tracks[0]) ** 2 + np.abs(tracks[1]) ** 2) * S_z
    return np.sqrt(np.trapezoid(np.abs(wk(f)) ** 2 * S, f, axis=-1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--freqs", type=int, default=400)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    model = s.ProbabilisticModel.paper(0.05)
    f = np.geomspace(0.3, 80.0, a.freqs)
    ride = s.RideAnalysis("C", 20.0, freqs_hz=f)
    freq = s.FrequencyAnalysis(f)
    n = a.samples

    def bare():
        for b0 in range(0, n, 1000):
            values = model.sample_values(b0, min(n, b0 + 1000), 1, "mc", n)
            ride.evaluate(model.parameters(values))

    def users():
        for b0 in range(0, n, 1000):
            values = model.sample_values(b0, min(n, b0 + 1000), 1, "mc", n)
            _four_frf_calls(model.parameters(values), f, 20.0)

    rows = {
        "ride Monte Carlo": _median(lambda: s.monte_carlo(model, ride, n, 1), a.repeat),
        "FRF Monte Carlo, same grid": _median(lambda: s.monte_carlo(model, freq, n, 1), a.repeat),
        "ride, bare batched evaluation": _median(bare, a.repeat),
        "seat a_w alone, four frf() calls per batch": _median(users, a.repeat),
    }
    for k, v in rows.items():
        print(f"{k:46s} {v:8.3f} s   ({n / v:,.0f} samples/s)")
    r, fr, bare_t, user = (rows[k] for k in rows)
    print(f"\nride / FRF Monte Carlo:             {r / fr:.2f}x  (target <= 2)")
    print(f"engine overhead over bare evaluation: {100 * (r / bare_t - 1):.1f} %  (target < 20 %)")
    print(f"four frf() calls (a_w only) / ride MC: {user / r:.2f}x")
    assert BLOCK == 250


if __name__ == "__main__":
    main()
