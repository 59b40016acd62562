"""The architecture is checked, not hoped for: derive -> generated -> suspension, and
inside the runtime the layers declared in pyproject.toml ([tool.importlinter])."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_runtime_layers_contract_is_kept():
    exe = shutil.which("lint-imports") or str(Path(sys.executable).parent / "lint-imports")
    r = subprocess.run([exe, "--config", str(ROOT / "pyproject.toml")], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "0 broken" in r.stdout


def test_only_the_command_line_imports_the_package_root():
    """Lower modules (the block evaluation a Dask worker runs above all) never import
    ``suspension`` itself: no cycle, and a worker does not pull in the whole API."""
    graph = grimp.build_graph("suspension")
    importers = {m for m in graph.find_modules_that_directly_import("suspension")}
    assert importers <= {"suspension.app.cli"}, sorted(importers)


@pytest.mark.parametrize("module", ["suspension", "suspension.engine.blocks", "suspension.engine.montecarlo"])
def test_runtime_never_imports_sympy_or_derive(module):
    code = (f"import sys, {module}; bad = [m for m in sys.modules if m.split('.')[0] in "
            "('sympy', 'derive')]; print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
