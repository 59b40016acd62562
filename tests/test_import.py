"""``import suspension`` loads only what every use needs: never SymPy, and none of the
heavy optional engines until they are asked for. How long it takes is measured in
``benchmarks/bench_import.py`` (a timing depends on the machine's load, not on the
code: the suite asserts none)."""

from __future__ import annotations

import subprocess
import sys

#: Loaded only when a feature that needs them runs (SymPy: never, at run time).
HEAVY = ("sympy", "casadi", "matplotlib", "xarray", "dask", "distributed", "numba",
         "exudyn", "h5py", "h5netcdf", "pandas", "SALib")


def test_import_loads_no_heavy_module():
    code = ("import sys\nimport suspension\n"
            "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd="/")
    loaded = set(out.stdout.split())
    assert "suspension" in loaded and "numpy" in loaded
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
