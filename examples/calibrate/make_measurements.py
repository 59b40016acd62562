"""Write the synthetic rig measurements of examples/calibrate.toml from a stated truth.

    python examples/calibrate/make_measurements.py

Four vehicles of the paper's platform whose tire stiffnesses Kn and tire dampings Rn
differ from the paper's values by the factors below (every other parameter the
paper's), on a four-post rig: posts 1-4 under dd, di, td, ti; the hubs 11-14 each to
its own post; plate points 21 at (0.6, 0.5) m and 22 at (-0.9, -0.6) m to every post;
accelerations (m/s^2 per m of post displacement) at 30 frequencies from 0.5 to 25 Hz,
with 1 % complex relative noise (seed 2026). One UFF file (dataset 58) per vehicle.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from suspension import Parameters
from suspension.solvers.frf import road_frf
from suspension.measured.rig import FRFRecord, VehicleMeasurement, write_uff

HERE = Path(__file__).resolve().parent
CORNERS = ("dd", "di", "td", "ti")
#: The truth: factors on the paper's Kn (1.207e6 N/m) and Rn (16500 N s/m) per corner.
TRUTH = {
    "veh01": {"Kn": (1.04, 0.97, 1.01, 0.95), "Rn": (0.92, 1.08, 1.00, 0.88)},
    "veh02": {"Kn": (0.96, 1.02, 1.06, 1.00), "Rn": (1.10, 0.95, 0.90, 1.05)},
    "veh03": {"Kn": (1.01, 1.05, 0.97, 1.03), "Rn": (0.97, 1.12, 1.06, 0.93)},
    "veh04": {"Kn": (0.98, 0.99, 1.03, 0.96), "Rn": (1.04, 0.89, 0.95, 1.09)},
}
SENSORS = {21: (0.6, 0.5), 22: (-0.9, -0.6)}
FREQS_HZ = np.geomspace(0.5, 25.0, 30)
NOISE = 0.01


def main() -> None:
    rng = np.random.default_rng(2026)
    w2 = (2 * np.pi * FREQS_HZ) ** 2
    for name, factors in TRUTH.items():
        p = Parameters.paper()
        p = p.replace(**{f"Kn_{c}": p.Kn_dd * f for c, f in zip(CORNERS, factors["Kn"])},
                      **{f"Rn_{c}": p.Rn_dd * f for c, f in zip(CORNERS, factors["Rn"])})
        H = road_frf(p, FREQS_HZ)[0]  # (n_freqs, post, dof), displacement per m
        rows = {11 + j: np.eye(7)[j] for j in range(4)}
        for node, (x, y) in SENSORS.items():
            rows[node] = np.array([0, 0, 0, 0, 1.0, y, -x])
        records = []
        for node, c in rows.items():
            posts = [node - 10] if node < 20 else [1, 2, 3, 4]
            for post in posts:
                h = -w2 * (H[:, post - 1, :] @ c)
                e = rng.standard_normal((2, h.size))
                records.append(FRFRecord(node, post, "acceleration", FREQS_HZ,
                                         h * (1 + NOISE * (e[0] + 1j * e[1]))))
        write_uff(HERE / f"{name}.uff", VehicleMeasurement(name, tuple(records)),
                  overwrite=True)  # this script's own files
        print(f"wrote {HERE / f'{name}.uff'}: {len(records)} records")


if __name__ == "__main__":
    main()
