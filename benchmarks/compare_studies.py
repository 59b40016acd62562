"""Compare two `suspension paper` output directories: every array of every NetCDF file
in ``results/`` (bit for bit, or the largest relative difference), and the report's
lines that differ.

    python benchmarks/compare_studies.py OLD_DIR NEW_DIR

Run the study of one commit into OLD_DIR and of another into NEW_DIR (e.g. an older
package via ``git archive <commit> suspension | tar -x -C TREE``, its ``generated/``
linked as ``TREE/suspension/_generated``, and ``PYTHONPATH=TREE python -m suspension
paper --out OLD_DIR``). The report's timing lines always differ.
"""

from __future__ import annotations

import argparse
import difflib
from pathlib import Path

import numpy as np
import xarray as xr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    a = ap.parse_args()
    compared = differ = 0
    for f in sorted((a.old / "results").glob("*.nc")):
        g = a.new / "results" / f.name
        if not g.exists():
            print(f"missing in {a.new}: {f.name}")
            differ += 1
            continue
        with xr.open_dataset(f, engine="h5netcdf") as x, xr.open_dataset(g, engine="h5netcdf") as y:
            for v in x.variables:
                compared += 1
                if v not in y.variables:
                    print(f"{f.name} {v}: missing in {a.new}")
                    differ += 1
                    continue
                u, w = x[v].values, y[v].values
                if np.array_equal(u, w, equal_nan=u.dtype.kind == "f"):
                    continue
                differ += 1
                if u.dtype.kind == "f" and u.shape == w.shape:
                    rel = np.nanmax(np.abs(u - w) / np.maximum(np.abs(u), np.finfo(float).tiny))
                    print(f"{f.name} {v}: differs, largest relative difference {rel:.3g}")
                else:
                    print(f"{f.name} {v}: differs")
    print(f"{compared} arrays compared, {differ} differ")
    old = (a.old / "report.md").read_text().splitlines()
    new = (a.new / "report.md").read_text().splitlines()
    lines = [line for line in difflib.unified_diff(old, new, lineterm="", n=0)
             if line[:1] in "+-" and not line.startswith(("+++", "---"))]
    print(f"report lines that differ: {len(lines)}")
    for line in lines:
        print("  " + line)


if __name__ == "__main__":
    main()
