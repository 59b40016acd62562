"""Every example scenario in examples/ runs with the command its first line names."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from helpers import cf_failures
from suspension.app import cli

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.toml"))
#: Fewer samples than the files ask for, to keep the suite fast (same code paths).
SMALL = {"mc": ["--samples", "250"], "comfort": ["--samples", "250"]}


def test_every_subcommand_has_an_example():
    commands = {re.match(r"# suspension (\w+)", p.read_text()).group(1) for p in EXAMPLES}
    assert commands >= {"model", "modes", "transient", "frf", "mc", "sensitivity", "comfort",
                        "design"}


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(path, tmp_path, monkeypatch):
    command = re.match(r"# suspension (\w+)", path.read_text()).group(1)
    args = [command, "--config", str(path)]
    if command != "model":
        args += ["--out", str(tmp_path / f"{path.stem}.nc")]
    if command in ("mc", "comfort", "sensitivity"):
        args += ["--no-progress"] if command != "sensitivity" else []
    args += SMALL.get(command, [])
    if command == "sensitivity":  # a smaller base through a copy of the scenario
        text = path.read_text().replace("n_base = 256", "n_base = 64")
        small = tmp_path / path.name
        small.write_text(text)
        args[2] = str(small)
    if command == "design":
        text = path.read_text().replace("samples = 200", "samples = 16").replace(
            "pareto = [0.24, 0.27, 0.3]", "pareto = [0.3]")
        small = tmp_path / path.name
        small.write_text(text)
        args[2] = str(small)
    assert cli.main(args) == 0
    if command != "model":
        out = tmp_path / f"{path.stem}.nc"
        assert out.stat().st_size > 0
        assert cf_failures(out) == []  # CF-1.10, every variable described
        import xarray as xr

        with xr.open_dataset(out, engine="h5netcdf") as ds:
            # provenance: what ran, which code, which libraries
            assert f"suspension {command} --config" in ds.attrs["history"]
            assert ds.attrs["commit"] and "numpy=" in ds.attrs["versions"]
            assert ds.attrs["Conventions"] == "CF-1.10" and ds.attrs["title"]
