"""The thread setting: SUSPENSION_THREADS caps the package's threads, BLAS's (for every
call of the process) and Numba's; garbage is refused by name."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

PROBE = r"""
import json, numpy as np
from threadpoolctl import threadpool_info
import suspension
from suspension import Parameters, frf, PAPER_LOAD
from suspension._parallel import for_chunks
seen = []
def chunk(sl):
    seen.append([i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"])
for_chunks(chunk, 4)
frf(Parameters.paper(), np.linspace(0.5, 5, 20), load=PAPER_LOAD)
out = {"outside": [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"],
       "inside": seen}
try:
    import numba
    from suspension._parallel import numba_threads
    numba_threads()
    out["numba"] = numba.get_num_threads()
except ImportError:
    pass
print(json.dumps(out))
"""


def _probe(env: dict) -> dict:
    full = {k: v for k, v in os.environ.items() if k not in ("SUSPENSION_THREADS",
                                                             "OPENBLAS_NUM_THREADS",
                                                             "OMP_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", PROBE], env={**full, **env},
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_one_thread_pins_blas_everywhere():
    got = _probe({"SUSPENSION_THREADS": "1"})
    assert got["outside"] and all(n == 1 for n in got["outside"])
    assert got["inside"] and all(n == 1 for chunk in got["inside"] for n in chunk)
    assert got.get("numba", 1) == 1


def test_threads_of_the_package_pin_blas_inside_the_chunks():
    got = _probe({"SUSPENSION_THREADS": "2"})
    # two package threads: BLAS at one thread in each chunk, at most two elsewhere
    assert got["inside"] and all(n == 1 for chunk in got["inside"] for n in chunk)
    assert all(n <= 2 for n in got["outside"])


@pytest.mark.parametrize("bad", ["0", "two", "-3"])
def test_a_bad_setting_is_refused_by_name(bad):
    env = {**os.environ, "SUSPENSION_THREADS": bad}
    # the library: an error where the threads are used (importing it does not fail)
    lib = subprocess.run([sys.executable, "-c", "import numpy as np, suspension; "
                          "suspension.frf(suspension.Parameters.paper(), [1.0], "
                          "load=suspension.PAPER_LOAD)"],
                         env=env, capture_output=True, text=True, timeout=60)
    assert lib.returncode != 0
    assert "InputError: SUSPENSION_THREADS is " + repr(bad) in lib.stderr
    # the command line: one line, exit 2 (found by the attack review: a traceback)
    cli = subprocess.run([sys.executable, "-m", "suspension", "modes"], env=env,
                         capture_output=True, text=True, timeout=60)
    lines = [ln for ln in cli.stderr.splitlines()
             if ln.strip() and "warn" not in ln.lower() and not ln.startswith("  ")]
    assert cli.returncode == 2 and len(lines) == 1 and "SUSPENSION_THREADS" in lines[0], \
        cli.stderr
