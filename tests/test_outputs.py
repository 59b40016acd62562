"""Output locations: what the package did not write is never replaced or deleted."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import suspension.study as study
from suspension.errors import OutputError
from suspension.netcdf import write_netcdf
from suspension.outputs import (
    MANIFEST,
    OutputDirectory,
    atomic_write,
    check_output_file,
    is_own_result,
    output_lock,
    remove_stale_temporaries,
)


def _ds():
    return xr.Dataset({"x": (("i",), np.arange(3.0))})


def _tree(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*"))
            if p.is_file()}


# -- single files ---------------------------------------------------------------------

def test_own_results_are_replaced_foreign_files_only_with_overwrite(tmp_path):
    own = write_netcdf(_ds(), tmp_path / "r.nc")
    assert is_own_result(own)
    write_netcdf(_ds(), own)  # replacing our own result needs nothing
    foreign = tmp_path / "data.nc"
    xr.Dataset({"y": (("j",), [1.0])}).to_netcdf(foreign, engine="h5netcdf")  # not ours
    before = foreign.read_bytes()
    with pytest.raises(OutputError, match="did not write.*--overwrite"):
        write_netcdf(_ds(), foreign)
    assert foreign.read_bytes() == before
    write_netcdf(_ds(), foreign, overwrite=True)
    assert is_own_result(foreign)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.nc", "r.nc"]


@pytest.mark.parametrize("make, message", [
    (lambda d: d / "sub", "is a directory"),
    (lambda d: Path("/dev/null"), "not a regular file"),
    (lambda d: d / "file.txt" / "x.nc", "[Nn]ot a directory"),
    (lambda d: "", "non-empty"),
    (lambda d: "   ", "non-empty"),
    (lambda d: 42, "must be a file path"),
    (lambda d: f"{d}/newdir/", "names a directory"),
])
def test_paths_that_are_never_written(tmp_path, make, message):
    (tmp_path / "sub").mkdir()
    (tmp_path / "file.txt").write_text("x")
    before = _tree(tmp_path)
    with pytest.raises(OutputError, match=message):
        check_output_file(make(tmp_path), overwrite=True)
    assert _tree(tmp_path) == before


def test_fifo_is_not_written_and_nothing_blocks(tmp_path):
    fifo = tmp_path / "pipe.nc"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="not a regular file"):
        write_netcdf(_ds(), fifo, overwrite=True)


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "r.nc"

    def failing(tmp):
        Path(tmp).write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OutputError, match="cannot write .*r.nc: No space left on device"):
        atomic_write(target, failing)
    assert list(tmp_path.iterdir()) == []


def test_stale_temporaries_are_removed_and_nothing_else(tmp_path):
    stale = tmp_path / f".r.nc.{'a' * 32}.tmp"
    stale.write_text("left by a killed run")
    keep = [tmp_path / ".r.nc.notours.tmp", tmp_path / "r.nc.tmp", tmp_path / f".x.nc.{'b' * 32}.tmp"]
    for k in keep:
        k.write_text("user")
    assert remove_stale_temporaries(tmp_path, ["r.nc"]) == [stale]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(k.name for k in keep)


def test_lock_refuses_a_second_holder_in_another_process(tmp_path):
    target = tmp_path / "r.nc"
    code = ("import sys, time; from pathlib import Path; from suspension.outputs import "
            "output_lock\nwith output_lock(Path(sys.argv[1])):\n print('held', flush=True); "
            "time.sleep(30)")
    p = subprocess.Popen([sys.executable, "-c", code, str(target)], stdout=subprocess.PIPE,
                         text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        with pytest.raises(OutputError, match=rf"another run is writing .* by process {p.pid}"):
            with output_lock(target):
                pass
    finally:
        p.kill()
        p.wait()
    with output_lock(target):  # the kernel released the dead holder's lock
        pass
    assert list(tmp_path.iterdir()) == []  # and the lock file is gone


# -- study directories -------------------------------------------------------------------

@pytest.fixture
def fake_study(monkeypatch):
    """run_paper_study with a study that writes two of its files quickly."""
    def fast(target, n, seed, progress, log, t_start):
        target.write("report.md", lambda tmp: Path(tmp).write_text(f"n = {n}\n"))
        target.write("results/frf_delta_0.05.nc", lambda tmp: _ds().to_netcdf(
            tmp, engine="h5netcdf"))
        return "V9-V12"

    monkeypatch.setattr(study, "_study", fast)
    return study.run_paper_study


def test_study_refuses_a_directory_with_foreign_files_and_deletes_nothing(tmp_path, fake_study):
    (tmp_path / "thesis.tex").write_text("chapter 1")
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "x.csv").write_text("1,2")
    before = _tree(tmp_path)
    with pytest.raises(OutputError, match=r"holds 2 file\(s\) that suspension did not write "
                                          r"\(data/, thesis.tex\)"):
        fake_study(tmp_path, n_samples=20)
    assert _tree(tmp_path) == before
    # --overwrite writes beside them and touches none of them
    s = fake_study(tmp_path, n_samples=20, overwrite=True)
    after = _tree(tmp_path)
    assert {k: after[k] for k in before} == before
    assert sorted(str(f.relative_to(tmp_path)) for f in s.files) == [
        "report.md", "results/frf_delta_0.05.nc"]


def test_study_replaces_only_its_own_previous_files(tmp_path, fake_study):
    out = tmp_path / "study"
    fake_study(out, n_samples=20)
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["status"] == "complete" and set(manifest["files"]) == {
        "report.md", "results/frf_delta_0.05.nc"}
    fake_study(out, n_samples=30)  # a previous study only: replaced without asking
    assert (out / "report.md").read_text() == "n = 30\n"
    (out / "report.md").write_text("my edits")  # edited: no longer the package's
    with pytest.raises(OutputError, match="holds report.md, which suspension did not write "
                                          r"\(or which was edited since\)"):
        fake_study(out, n_samples=20, overwrite=True)
    assert (out / "report.md").read_text() == "my edits"


def test_study_output_that_is_a_file_or_empty_is_refused_before_computing(tmp_path,
                                                                          monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("computed although the output was unusable")

    monkeypatch.setattr(study, "_study", never)
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(OutputError, match="exists and is not a directory"):
        study.run_paper_study(f, n_samples=20)
    with pytest.raises(OutputError, match="non-empty"):
        study.run_paper_study("", n_samples=20)
    assert f.read_text() == "x"


def test_interrupted_study_keeps_what_it_finished(tmp_path, monkeypatch):
    def dies(target, n, seed, progress, log, t_start):
        target.write("report.md", lambda tmp: Path(tmp).write_text("first part"))
        raise KeyboardInterrupt

    monkeypatch.setattr(study, "_study", dies)
    out = tmp_path / "study"
    with pytest.raises(KeyboardInterrupt):
        study.run_paper_study(out, n_samples=20)
    assert (out / "report.md").read_text() == "first part"
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["status"] == "interrupted" and "report.md" in manifest["files"]
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "report.md"]  # no lock, no tmp


def test_cli_paper_in_the_current_directory_refuses_and_deletes_nothing(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    r = subprocess.run([sys.executable, "-m", "suspension", "paper", "--out", ".",
                        "--samples", "20", "--no-progress"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "did not write (notes.txt)" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_cli_single_file_outputs_refuse_foreign_files(tmp_path):
    (tmp_path / "x.nc").write_text("someone's data")
    for cmd in (["frf"], ["modes"], ["mc", "--samples", "250"]):
        r = subprocess.run([sys.executable, "-m", "suspension", *cmd, "--out", "x.nc",
                            "--no-progress"][: None if cmd[0] == "mc" else -1],
                           cwd=tmp_path, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
        assert "did not write" in r.stderr
    r = subprocess.run([sys.executable, "-m", "suspension", "frf", "--out", "/dev/full",
                        "--overwrite"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "not a regular file" in r.stderr
    assert (tmp_path / "x.nc").read_text() == "someone's data"
    r = subprocess.run([sys.executable, "-m", "suspension", "frf", "--out", "x.nc",
                        "--overwrite"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert is_own_result(tmp_path / "x.nc")


def test_output_directory_checks_have_no_side_effects(tmp_path):
    target = tmp_path / "new" / "deeper"
    OutputDirectory(target, ["report.md"], {})
    assert not (tmp_path / "new").exists()


def test_study_too_large_for_memory_is_refused_before_touching_the_directory(tmp_path):
    from suspension.errors import ResourceError

    with pytest.raises(ResourceError, match=r"needs about .* of memory \(1000000000 samples"):
        study.run_paper_study(tmp_path / "s", n_samples=10**9)
    assert list(tmp_path.iterdir()) == []
