"""Hostile use of keep_samples, the side processes, frf(dofs=...) and the compiled
nonlinear route: each test is a problem an attack review found (and that was fixed)."""

from __future__ import annotations

import os
import sys
import time
import types
from types import SimpleNamespace

import numpy as np
import pytest

import suspension as s
from suspension.errors import InputError
from suspension.frf import PAPER_LOAD, frf
from suspension.side_process import SideCall, SideCallLost


# -- frf(dofs=...) ------------------------------------------------------------------

@pytest.mark.parametrize("dofs", [5, 2.5, object()])
def test_frf_dofs_not_a_sequence_is_an_input_error(dofs):
    with pytest.raises(InputError, match="dofs is .*non-empty sequence of DOF names"):
        frf(s.Parameters.paper(), [1.0], load=PAPER_LOAD, dofs=dofs)


def test_frf_dofs_any_iterable_of_names():
    p = s.Parameters.paper()
    full = frf(p, [0.5, 3.0], load=PAPER_LOAD)
    r = frf(p, [0.5, 3.0], load=PAPER_LOAD, dofs=iter(["u_ss", "u_dd"]))
    assert r.dof_names == ("u_ss", "u_dd")
    np.testing.assert_array_equal(r.H, full.H[:, [4, 0]])
    r = frf(p, [0.5, 3.0], load=PAPER_LOAD, dofs=np.array(["phi_xx"]))
    assert r.dof_names == ("phi_xx",) and type(r.dof_names[0]) is str


# -- keep_samples ---------------------------------------------------------------------

def test_keep_samples_recipe_regenerates_a_latin_hypercube():
    m = s.ProbabilisticModel.paper(0.05)
    a = s.FrequencyAnalysis(np.geomspace(0.5, 20.0, 12))
    kept = s.monte_carlo(m, a, 300, 3, sampler="lhs")
    lean = s.monte_carlo(m, a, 300, 3, sampler="lhs", keep_samples=False)
    assert lean.samples is None
    # the recipe the result itself gives (and the docstring and README give)
    assert "sample_values(0, N, seed, sampler, N)" in lean.attrs["samples_kept"]
    n, seed, sampler = lean.n_samples, int(lean.attrs["seed"]), str(lean.attrs["sampler"])
    np.testing.assert_array_equal(m.sample_values(0, n, seed, sampler, n), kept.samples)


# -- side processes ---------------------------------------------------------------------

def _noise_then_value():
    os.write(1, b"a C library writes here\n")
    return 42


def test_side_call_survives_output_on_file_descriptor_1():
    assert SideCall(os.write, 1, b"noise\n").result(timeout=60) == 6
    assert SideCall(_noise_then_value).result(timeout=60) == 42


def test_side_call_names_a_function_the_worker_cannot_import(monkeypatch):
    mod = types.ModuleType("only_in_this_process")
    exec("def f():\n    return 1\n", mod.__dict__)
    monkeypatch.setitem(sys.modules, "only_in_this_process", mod)
    call = SideCall(mod.f)
    with pytest.raises(SideCallLost, match="cannot be unpickled in the worker.*"
                                           "only_in_this_process"):
        call.result(timeout=60)


def test_waiting_for_warm_up_interrupted_stops_its_process():
    from suspension import study

    call = SideCall(time.sleep, 60)
    try:
        def interrupted(timeout=None):
            raise KeyboardInterrupt
        call.result = interrupted
        ctx = SimpleNamespace(results={"warm": {"nonlinear": call}})
        with pytest.raises(KeyboardInterrupt):
            study._wait_for_warming(ctx, "nonlinear")
        # the study's handler can no longer reach it (taken out of results["warm"]): it
        # must be stopped here, not left running after the study has gone
        assert call.proc.poll() is not None
    finally:
        call.cancel()


# -- the compiled nonlinear route ------------------------------------------------------

def test_compiled_route_sees_a_ctrl_c_between_chunks_of_samples(monkeypatch):
    from suspension import nonlinear, nonlinear_kernel
    from suspension.nonlinear import NonlinearElements, integrate, static_state

    if not nonlinear_kernel.available():
        pytest.skip("needs Numba")
    ps = s.ProbabilisticModel.paper(0.1).sample(600, 1)
    t = np.linspace(0.0, 0.05, 6)
    el = NonlinearElements()
    st = static_state(ps, el)
    x0 = np.concatenate([st + 1e-3, np.zeros_like(st)], axis=1)
    whole, _ = integrate(ps, t, x0, el, static=st, kernel=True)
    run, seen = nonlinear_kernel.run, []

    def counting(variant, *args):
        run(variant, *args)
        seen.append(args[2].shape[0])  # x0's samples in this call

    monkeypatch.setattr(nonlinear_kernel, "run", counting)
    Y, _ = integrate(ps, t, x0, el, static=st, kernel=True)
    np.testing.assert_array_equal(Y, whole)  # chunks: the same bits
    assert sum(seen) == 600 and max(seen) < 600  # a Ctrl-C waits for a chunk, not all

    def interrupted(variant, *args):  # a Ctrl-C arriving during the first call
        counting(variant, *args)
        raise KeyboardInterrupt

    seen.clear()
    monkeypatch.setattr(nonlinear_kernel, "run", interrupted)
    with pytest.raises(KeyboardInterrupt):
        integrate(ps, t, x0, el, static=st, kernel=True)
    assert seen[0] < 600


def test_a_side_call_ends_soon_after_its_caller_is_killed(tmp_path):
    """A SIGKILLed caller closes no pipe the worker still reads (the call was sent):
    the worker must notice by itself, not compute on as an orphan."""
    import signal
    import subprocess

    script = tmp_path / "caller.py"
    script.write_text(
        "import os, signal, time\n"
        "from suspension.side_process import SideCall\n"
        "call = SideCall(time.sleep, 120)\n"
        "print(call.proc.pid, flush=True)\n"
        "time.sleep(1.0)\n"
        "os.kill(os.getpid(), signal.SIGKILL)\n")
    caller = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                            timeout=60)
    assert caller.returncode == -signal.SIGKILL
    worker = int(caller.stdout.split()[0])
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    os.kill(worker, signal.SIGKILL)
    pytest.fail(f"worker {worker} still ran 10 s after its caller was killed")


@pytest.mark.parametrize("kwargs, message", [
    ({"rtol": float("nan")}, r"rtol is nan; it must be > 0"),
    ({"rtol": 0.0}, r"rtol is 0.0; it must be > 0"),
    ({"atol": -1e-9}, r"atol is -1e-09; it must be > 0"),
    ({"max_steps": -5}, r"max_steps is -5; it must be an integer >= 1"),
    ({"max_steps": 2.5}, r"max_steps is 2.5; it must be an integer"),
])
def test_the_nonlinear_integrator_refuses_bad_tolerances_by_name(kwargs, message):
    from suspension.nonlinear import integrate

    p = s.Parameters.paper()
    with pytest.raises(InputError, match=message):
        integrate(p, np.linspace(0.0, 0.01, 3), np.zeros((1, 14)), **kwargs)


# -- keep_complex and the response spool ----------------------------------------------

@pytest.mark.parametrize("second", [{"keep_responses": True, "keep_complex": False},
                                    {"keep_responses": False}])
def test_a_run_over_an_interrupted_one_leaves_none_of_its_spool_files(
        tmp_path, monkeypatch, second):
    """An interrupted FRF run that kept its responses leaves its spool (the magnitudes
    and the complex H, 2/3 of it); a run started over at that output (overwrite) that
    keeps less (keep_complex=False, or no responses) must not leave those files behind."""
    import importlib

    from suspension.stochastic import BLOCK

    mc = importlib.import_module("suspension.montecarlo")
    model = s.ProbabilisticModel.paper(0.1)
    a = s.FrequencyAnalysis(np.linspace(0.2, 25.0, 30))
    real, calls = mc.evaluate_blocks, []

    def dying(spec, first, last):
        calls.append(first)
        if len(calls) == 3:
            raise KeyboardInterrupt("simulated interruption")
        return real(spec, first, last)

    path = tmp_path / "run.nc"
    monkeypatch.setattr(mc, "evaluate_blocks", dying)
    with pytest.raises(KeyboardInterrupt):
        s.monte_carlo(model, a, 4 * BLOCK, seed=3, keep_responses=True, batch_size=BLOCK,
                      output=path, checkpoint_s=0.0)
    monkeypatch.setattr(mc, "evaluate_blocks", real)
    assert (tmp_path / ".run.nc.H.bin").exists()
    s.monte_carlo(model, a, 4 * BLOCK, seed=3, batch_size=BLOCK, output=path,
                  overwrite=True, **second)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.nc"]


# -- exact_percentiles ------------------------------------------------------------------

@pytest.mark.parametrize("levels", [[101.0], [-1.0], [float("nan")], [50.0, 100.0 + 1e-13]])
def test_exact_percentiles_refuse_the_levels_numpy_refuses(levels):
    """np.percentile refuses a level outside [0, 100] (or NaN); exact_percentiles,
    which claims its numbers, must not answer it with the maximum or the minimum."""
    from suspension.statistics import exact_percentiles

    x = np.random.default_rng(0).standard_normal((50, 3))
    with pytest.raises(ValueError, match=r"Percentiles must be in the range \[0, 100\]"):
        np.percentile(x, levels, axis=0)
    with pytest.raises(ValueError, match=r"Percentiles must be in the range \[0, 100\]"):
        exact_percentiles(x, np.asarray(levels))


@pytest.mark.parametrize("dtype", [np.float32, np.float16, np.int64])
def test_exact_percentiles_are_numpys_for_levels_of_any_dtype(dtype):
    """np.percentile divides the levels by 100 in their own dtype (float32 levels: in
    float32); the same levels must give its numbers here too."""
    from suspension.statistics import exact_percentiles

    x = np.random.default_rng(1).standard_normal((1001, 40))
    levels = np.array([2.5, 33.3, 97.5] if dtype is not np.int64 else [3, 33, 97], dtype=dtype)
    np.testing.assert_array_equal(exact_percentiles(x, levels),
                                  np.percentile(x, levels, axis=0))


# -- the compiled nonlinear route's arrays ---------------------------------------------

@pytest.mark.parametrize("seat", [False, True])
def test_the_nonlinear_kernel_stays_inside_its_arrays(monkeypatch, seat):
    """The kernel run as plain Python (what NUMBA_DISABLE_JIT=1 runs; NumPy checks every
    index, which compiled code does not): its element forces and deflections need one
    entry per element (10, 11 with a seat), not one per entry of the widest row of the
    equations' plan (6), which made the compiled loops write and read past their arrays."""
    from suspension import nonlinear_kernel as nk
    from suspension.nonlinear import NonlinearElements, integrate, static_state

    if not nk.available():
        pytest.skip("needs Numba")
    for name in ("_kernel", "_rhs", "_inputs", "_terms_platform", "_terms_seat"):
        monkeypatch.setattr(nk, name, getattr(nk, name).py_func)
    monkeypatch.setattr(nk, "prange", range)
    p = s.Parameters.paper().with_seat() if seat else s.Parameters.paper()
    ps = p.replace(M_s=np.full(2, p.M_s))
    t = np.linspace(0.0, 0.02, 5)
    el = NonlinearElements(tire_lift_off=True, bump_clearance_m=0.06,
                           stop_stiffness_N_per_m=2e5, stop_cubic_N_per_m3=5e7)
    st = static_state(ps, el)
    x0 = np.concatenate([st + 1e-3, np.zeros_like(st)], axis=1)
    Y, _ = integrate(ps, t, x0, el, static=st, kernel=True)
    ref, _ = integrate(ps, t, x0, el, static=st, kernel=False)
    np.testing.assert_allclose(Y, ref, rtol=1e-9, atol=1e-12)


# -- a damaged Numba cache --------------------------------------------------------------

@pytest.mark.parametrize("damage", ["empty index", "garbage index", "truncated data"])
def test_a_damaged_numba_cache_file_is_compiled_again_not_raised(tmp_path, monkeypatch,
                                                                  damage):
    """Numba raises (EOFError, UnpicklingError) on a cache index or data file it cannot
    unpickle, on every call from then on (numba/numba#10434): one truncated .nbi made
    the paper study fail at its first FRF or ride step. A guarded kernel compiles again
    instead, and rewrites its cache."""
    pytest.importorskip("numba")
    import importlib
    from pathlib import Path

    from suspension._numba_cache import holds

    src = tmp_path / "damaged_cache_mod.py"
    src.write_text("import numba\nfrom suspension._numba_cache import guarded\n"
                   "f = guarded(numba.njit(cache=True)(lambda x: x + 1))\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    mod = importlib.import_module("damaged_cache_mod")
    try:
        assert mod.f(1) == 2  # compiled and cached
        index = Path(mod.f._cache._cache_file._index_path)
        (data,) = index.parent.glob(index.name.split(".py")[0] + "*.nbc")
        if damage == "empty index":
            index.write_bytes(b"")
        elif damage == "garbage index":
            index.write_bytes(b"garbage\n" * 10)
        else:
            data.write_bytes(data.read_bytes()[:40])
        mod = importlib.reload(mod)  # as a later process: a new dispatcher, the same files
        assert not holds(mod.f) or damage == "truncated data"  # holds itself never raises
        assert mod.f(1) == 2
        assert holds(mod.f)  # the cache is whole again
        mod = importlib.reload(mod)
        assert mod.f(2) == 3
    finally:
        sys.modules.pop("damaged_cache_mod", None)


def test_every_cached_kernel_of_the_package_is_guarded():
    pytest.importorskip("numba")
    from suspension import frf_kernel, nonlinear_kernel, ride_kernel, stats_kernel

    kernels = [frf_kernel._kernel, ride_kernel._kernel, stats_kernel._compiled(),
               *(getattr(nonlinear_kernel, k) for k in ("_kernel", "_rhs", "_inputs",
                                                        "_terms_platform", "_terms_seat"))]
    for k in kernels:
        assert hasattr(k._cache.load_overload, "__wrapped__"), k


# -- composition (attack 118471e) --------------------------------------------------------
#
# A setting one command honours was accepted by another and silently ignored (exit 0,
# the result file recording the setting). Each case of the attack about such a setting,
# by its name; the whole commands x settings matrix is tests/test_composition.py.

def _cli(tmp_path, capsys, command, toml, *extra):
    from suspension import cli

    cfg = tmp_path / f"{command}-{len(list(tmp_path.iterdir()))}.toml"
    cfg.write_text(toml)
    out = cfg.with_suffix(".nc")
    capsys.readouterr()
    rc = cli.main([command, "--config", str(cfg), "--out", str(out), *extra])
    return rc, out, capsys.readouterr()


def _data(path):
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return {k: np.asarray(ds[k].values) for k in [*ds.data_vars, *ds.coords]}


_NL_NP = """
[model]
dynamics = "nonlinear"
[nonparametric]
delta_K = 0.5
[monte_carlo]
analysis = "transient"
samples = 20
[initial]
U0 = "static"
dU0 = [0, 0, 0, 0, 0.3, 0.2, 0]
[time]
t_end_s = 1.0
dt_s = 0.01
"""


def test_nl_nonparametric(tmp_path, capsys):
    """The nonlinear transient Monte Carlo takes the random matrices: a spread, and the
    engine's numbers (the random matrices replace the linear part, suspension.nonlinear)."""
    from suspension.nonlinear import NonlinearElements
    from suspension.nonparametric import NonparametricModel

    rc, out, cap = _cli(tmp_path, capsys, "mc", _NL_NP, "--no-progress")
    assert rc == 0, cap.err
    r = s.MonteCarloResult.from_netcdf(out)
    motion = np.abs(r.mean[1:] - r.mean[0]).max()
    assert r.std[1:].max() > 0.05 * motion  # the attack saw std <= 1.3e-16
    direct = s.monte_carlo(NonparametricModel(s.Parameters.paper(), delta_K=0.5),
                           s.TransientAnalysis(np.linspace(0, 1, 101), U0="static",
                                               dU0=[0, 0, 0, 0, 0.3, 0.2, 0], model="nonlinear",
                                               elements=NonlinearElements()), 20, seed=1)
    np.testing.assert_array_equal(r.std, direct.std)
    np.testing.assert_array_equal(r.mean, direct.mean)


def test_nl_nonparametric_with_the_casadi_backend_is_refused(tmp_path, capsys):
    rc, out, cap = _cli(tmp_path, capsys, "mc", _NL_NP.replace(
        'samples = 20', 'samples = 20\nbackend = "casadi"'), "--no-progress")
    assert rc == 2 and not out.exists()
    assert cap.err.count("\n") == 1 and "[monte_carlo] backend" in cap.err
    with pytest.raises(InputError, match="backend is 'casadi'; the nonlinear model"):
        s.transient(s.Parameters.paper(), np.linspace(0, 0.1, 11), model="nonlinear",
                    backend="casadi")


def test_np_comfort_ignored(tmp_path, capsys):
    """comfort with [nonparametric] and no [dispersions]: the ride measures' distribution
    under random matrices, bit for bit what mc --analysis ride gives."""
    toml = "[nonparametric]\ndelta_K = 0.3\n[monte_carlo]\nsamples = 50\n"
    rc, out, cap = _cli(tmp_path, capsys, "comfort", toml, "--no-progress")
    assert rc == 0, cap.err
    assert "50 samples (random matrices (SE+) uncertain)" in cap.out
    rc, ride, cap = _cli(tmp_path, capsys, "mc", toml + 'analysis = "ride"\nkeep_responses = true\n',
                         "--no-progress")
    assert rc == 0, cap.err
    a, b = _data(out), _data(ride)
    assert a.keys() == b.keys() and "response" in a
    for k in a:
        assert a[k].tobytes() == b[k].tobytes(), k
    r = s.MonteCarloResult.from_netcdf(out)
    assert r.n_samples == 50 and r.std[0, 0] > 0.01 * r.mean[0, 0]  # a_w scatters


def test_np_comfort_ignored_nominal_run_settings_are_refused(tmp_path, capsys):
    """Without a scatter the measures are nominal: [monte_carlo] samples (or --samples)
    has nothing to act on, and is refused by name."""
    rc, out, cap = _cli(tmp_path, capsys, "comfort", "[monte_carlo]\nsamples = 50\n")
    assert rc == 2 and not out.exists()
    assert "[monte_carlo] samples is not taken by suspension comfort" in cap.err
    rc, out, cap = _cli(tmp_path, capsys, "comfort", "", "--samples", "50")
    assert rc == 2 and "[monte_carlo] samples (--samples)" in cap.err


def test_np_sens_ignored(tmp_path, capsys):
    """Sobol' indices with [nonparametric]: the random stiffness matrix is one more input
    group (random_K), and the indices change."""
    toml = ("[dispersions]\npaper = 0.05\n[sensitivity]\nquantities = [\"peak:u_dd\"]\n"
            "n_base = 32\nbootstrap = 10\nlocal = false\n[frequency]\nn = 40\n")
    rc, plain, cap = _cli(tmp_path, capsys, "sensitivity", toml, "--no-progress")
    assert rc == 0, cap.err
    rc, out, cap = _cli(tmp_path, capsys, "sensitivity", toml + "[nonparametric]\ndelta_K = 0.3\n",
                        "--no-progress")
    assert rc == 0, cap.err
    a, b = _data(plain), _data(out)
    assert list(b["variable"]) == list(a["variable"]) + ["random_K"]
    ix = list(b["variable"]).index("random_K")
    # SE+ with delta_K = 0.3 against the parts' 5 %: the matrix carries most of the variance
    assert b["sobol_index"][1, 0, ix] > 0.5
    assert b["sobol_index"][1, 0, ix] > 3 * b["sobol_index_conf"][1, 0, ix]


def test_np_sens_ignored_local_sensitivity_refuses_models_and_random_matrices():
    from suspension.local_sensitivity import local_sensitivity
    from suspension.nonparametric import NonparametricModel

    m = NonparametricModel(s.Parameters.paper(), delta_K=0.3)
    with pytest.raises(TypeError, match="give its mean parameters"):
        local_sensitivity(m, ["frequency:1"])
    with pytest.raises(InputError, match="random matrices do not have"):
        local_sensitivity(m.matrix_samples(1, seed=1), ["frequency:1"])


def test_np_sens_ignored_a_user_function_is_refused_random_matrices():
    """A quantity of the user's is a function of the parameters: it is not known to use
    the random matrices, so a nonparametric model is refused rather than ignored."""
    from suspension.nonparametric import NonparametricModel
    from suspension.quantities import Quantities
    from suspension.sensitivity import sobol_indices

    m = NonparametricModel(s.Parameters.paper(), {"K_dd": 0.1}, delta_K=0.3)
    q = Quantities([("k", lambda p: np.asarray(p.K_dd, dtype=float))])
    with pytest.raises(InputError, match="does not declare that it takes random matrices"):
        sobol_indices(m, q, n_base=32)
    with pytest.raises(InputError, match="does not declare that it takes random matrices"):
        s.monte_carlo(m, q, 10, seed=1)


def _design_toml(extra: str) -> str:
    return ("[design]\nvariables = { R_front = [2e3, 4e4] }\nsamples = 20\nstarts = 1\n"
            + extra)


def _refused_or_acts(tmp_path, capsys, with_np: str, without_np: str):
    rc, out, cap = _cli(tmp_path, capsys, "design", with_np)
    if rc == 2:  # refused: by name, before anything is written
        assert cap.err.count("\n") == 1 and "[nonparametric] delta_K" in cap.err
        assert not out.exists() and not out.with_suffix(".md").exists()
        return
    assert rc == 0, cap.err  # or acts: another robust design than without the matrices
    rc, ref, cap2 = _cli(tmp_path, capsys, "design", without_np)
    assert rc == 0, cap2.err
    a, b = _data(out), _data(ref)
    assert a.keys() != b.keys() or any(a[k].tobytes() != b[k].tobytes() for k in a)


def test_de_nonparametric(tmp_path, capsys):
    _refused_or_acts(tmp_path, capsys,
                     _design_toml("[dispersions]\npaper = 0.05\n[nonparametric]\ndelta_K = 0.3\n"),
                     _design_toml("[dispersions]\npaper = 0.05\n"))


def test_de_np_only(tmp_path, capsys):
    # without the matrices the scenario has no scatter: compare with the deterministic
    # design's (dispersions all zero)
    _refused_or_acts(tmp_path, capsys, _design_toml("[nonparametric]\ndelta_K = 0.3\n"),
                     _design_toml("[dispersions]\npaper = 0.0\n"))
