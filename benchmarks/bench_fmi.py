"""The FMI 2.0 export: compile time, simulation time and agreement with the package.

    python benchmarks/bench_fmi.py [--t-end 2.0] [--road-class E] [--rtol 1e-10]

Exports the linear and the nonlinear paper platform (the nonlinear one with tire lift-off,
bump and rebound stops and asymmetric dampers), drives each with FMPy in Model Exchange
(CVODE) and Co-Simulation (the FMU's Dormand-Prince integrator) over an ISO 8608 road at
20 m/s, the road linear between the samples of a 1 ms grid (as in tests/test_fmi.py), and
prints the compile time, the simulation time and max |FMU - package| over the peak of the
package's motion (DOFs, their rates, and the seat, tire and strut outputs).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import suspension  # noqa: E402
from suspension.ride.road import iso8608_profile, wheel_inputs  # noqa: E402
import test_fmi as tf  # noqa: E402  (the drive, the road-holding instances, the outputs)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--road-class", default="E")
    ap.add_argument("--rtol", type=float, default=1e-10)
    a = ap.parse_args()
    tf.RTOL = a.rtol
    p = suspension.Parameters.paper()
    t = np.arange(0.0, a.t_end + tf.DT / 2, tf.DT)
    z0, dz0 = wheel_inputs(iso8608_profile(a.road_class, seed=3), t, 20.0, p)
    with tempfile.TemporaryDirectory() as d:
        for dynamics in ("linear", "nonlinear"):
            el = tf.ELEMENTS if dynamics == "nonlinear" else None
            t0 = time.perf_counter()
            fmu = suspension.export_fmu(Path(d) / f"{dynamics}.fmu", p, dynamics, el,
                                        seat_xy_m=tf.SEAT_XY, seat_h_m=tf.SEAT_H)
            total = time.perf_counter() - t0
            print(f"{dynamics}: export {total:.2f} s, of which compiling {fmu.compile_s:.2f} s "
                  f"({fmu.compiler})")
            kw = ({"model": "nonlinear", "elements": el, "rtol": 1e-12}
                  if dynamics == "nonlinear" else {})
            r = suspension.transient(p, t, U0="static", z0=z0, dz0=dz0, derivatives=True, **kw)
            expected = tf._expected_outputs(p, r, z0, dz0, dynamics)
            names = [*p.dof_names, *(f"d{q}" for q in p.dof_names), *expected]
            for kind in ("ModelExchange", "CoSimulation"):
                t0 = time.perf_counter()
                res = tf._simulate(fmu, kind, tf._Road(t, z0, dz0, tf._vrs(fmu)), names,
                                   t_end=a.t_end)
                wall = time.perf_counter() - t0
                U = np.stack([res[q] for q in p.dof_names], axis=-1)
                dU = np.stack([res[f"d{q}"] for q in p.dof_names], axis=-1)
                e_u = np.abs(U - r.U).max() / np.abs(r.U - r.U_static).max()
                e_du = np.abs(dU - r.dU).max() / np.abs(r.dU).max()
                e_y = max(np.abs(res[n] - w).max() / np.abs(w).max()
                          for n, w in expected.items())
                print(f"  {kind:13s} {wall:6.2f} s for {a.t_end:g} s: max |FMU - package| / "
                      f"peak: U {e_u:.2e}, dU {e_du:.2e}, seat/tire/strut outputs {e_y:.2e}")


if __name__ == "__main__":
    main()
