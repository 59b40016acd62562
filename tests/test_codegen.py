"""Generated code: drift, determinism, headers, and three evaluations that must agree."""

from __future__ import annotations

import ast
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

from derive import codegen, symbols as s
from derive.platform import derive, road_input_matrices
from suspension._generated import casadi_model, numpy_model


def test_generated_code_is_current():
    files = codegen.render()
    stale = codegen.stale(files)
    assert not stale, f"generated/ is stale: run python -m derive ({stale})"


def test_generation_is_deterministic(tmp_path):
    """Two fresh processes with different hash seeds (set and dict orders) write
    byte-identical files, equal to this process's render (no cache shared)."""
    import os
    import shutil

    for seed in ("1", "2"):
        out = tmp_path / seed
        out.mkdir()
        r = subprocess.run([sys.executable, "-m", "derive", "--generated", str(out)],
                           cwd=codegen.ROOT, capture_output=True, text=True,
                           env={**os.environ, "PYTHONHASHSEED": seed})
        assert r.returncode == 0, r.stderr
    for path, text in codegen.render().items():
        assert (tmp_path / "1" / path.name).read_text() == text
        assert (tmp_path / "2" / path.name).read_bytes() == (tmp_path / "1" / path.name).read_bytes()
    shutil.rmtree(tmp_path / "2")


def test_check_command_reports_stale_file(tmp_path):
    """On a copy of generated/ (the checked-in files are never edited by tests): one
    ``--check`` names a hand-edited file and a missing one (each derivation is a
    process of about 9 s); once the files are written again (what ``python -m derive
    --generated`` writes: test_generation_is_deterministic runs that), it passes."""
    import shutil

    copy = tmp_path / "generated"
    shutil.copytree(codegen.GENERATED, copy)
    target = copy / "numpy_model.py"
    target.write_text(target.read_text() + "\n# hand edit\n")
    missing = copy / "casadi_model.py"
    assert missing.exists()
    missing.unlink()
    out = subprocess.run([sys.executable, "-m", "derive", "--check", "--generated", str(copy)],
                         cwd=codegen.ROOT, capture_output=True, text=True)
    assert out.returncode == 1 and "stale" in out.stderr
    assert "numpy_model.py" in out.stderr  # edited
    assert "casadi_model.py" in out.stderr  # missing is stale too
    others = [p.name for p in codegen.render() if p.name not in ("numpy_model.py",
                                                                  "casadi_model.py")]
    assert others and not any(name in out.stderr for name in others)  # only those two
    for path, text in codegen.render().items():
        (copy / path.name).write_text(text)
    ok = subprocess.run([sys.executable, "-m", "derive", "--check", "--generated", str(copy)],
                        cwd=codegen.ROOT, capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr


def test_headers_and_docstrings():
    for path, text in codegen.render().items():
        assert "DO NOT EDIT" in text and f"SymPy version: {sp.__version__}" in text
        assert codegen.inputs_hash() in text
        tree = ast.parse(text)
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and not node.name.startswith("_"):
                doc = ast.get_docstring(node)
                assert doc and ("Returns" in doc), f"{path.name}:{node.name} lacks a docstring"


def test_generator_refuses_undeclared_symbol():
    stray = sp.Symbol("stray")
    with pytest.raises(codegen.GenerationError, match="stray, which is not a declared argument"):
        codegen._expr(s.params["K_dd"] * stray, set(s.params.values()), "K[0, 0]")


def test_generator_refuses_functions():
    with pytest.raises(codegen.GenerationError, match="only rational expressions"):
        codegen._expr(sp.sin(s.params["e_d"]), set(s.params.values()), "K[0, 0]")


#: Order of magnitude of each platform parameter (SI units), by name or name prefix.
SCALES = {"K_arb": 3e5, "M_s": 1.6e4, "M": 400.0, "I": 1.2e4, "K": 1.5e5, "Kn": 1.2e6,
          "R": 1.2e4, "Rn": 1.6e4, "b": 1.0, "e": 1.0, "L": 0.5, "Ln": 0.2, "g": 9.81}


def _scale(name):
    for key in (name, name.rsplit("_", 1)[0], name.split("_")[0]):
        if key in SCALES:
            return SCALES[key]
    raise KeyError(name)


def _random_values(rng, n):
    """``n`` random values of each platform parameter, near its physical scale (the
    seat variant's modules are tested in tests/test_seat_derivation.py)."""
    return {name: _scale(name) * rng.uniform(0.3, 1.7, n) for name in s.PARAMETER_NAMES}


def test_numpy_casadi_and_sympy_agree_on_random_parameters():
    rng = np.random.default_rng(7)
    n = 6
    values = _random_values(rng, n)
    inputs = {name: rng.normal(size=n) for name in s.LOAD_NAMES + s.ROAD_NAMES + s.ROAD_RATE_NAMES}
    d = derive()
    Kz, Rz = road_input_matrices()
    symbolic = {"mass_matrix": d.M, "damping_matrix": d.R, "stiffness_matrix": d.K,
                "road_stiffness_matrix": Kz, "road_damping_matrix": Rz}
    funcs = casadi_model.functions()
    args = [values[k] for k in s.PARAMETER_NAMES]
    for name, mat in symbolic.items():
        np_out = getattr(numpy_model, name)(*args)
        for i in range(n):
            subs = {s.params[k]: values[k][i] for k in s.PARAMETER_NAMES}
            direct = np.array(mat.subs(subs), dtype=float)
            cas = np.array(funcs[name]([values[k][i] for k in s.PARAMETER_NAMES]))
            np.testing.assert_allclose(np_out[i], direct, rtol=1e-13, atol=1e-12)
            np.testing.assert_allclose(cas, direct, rtol=1e-13, atol=1e-12)
    u_names = s.LOAD_NAMES + s.ROAD_NAMES + s.ROAD_RATE_NAMES
    F_np = numpy_model.force_vector(*args, *[inputs[k] for k in u_names])
    for i in range(n):
        subs = {s.params[k]: values[k][i] for k in s.PARAMETER_NAMES}
        subs.update({sym: inputs[k][i] for k, sym in {**s.loads, **s.road, **s.road_rate}.items()
                     if k in u_names})
        direct = np.array(d.F.subs(subs), dtype=float)[:, 0]
        cas = np.array(funcs["force_vector"]([values[k][i] for k in s.PARAMETER_NAMES],
                                             [inputs[k][i] for k in u_names]))[:, 0]
        np.testing.assert_allclose(F_np[i], direct, rtol=1e-13)
        np.testing.assert_allclose(cas, direct, rtol=1e-13)


def test_casadi_rhs_matches_numpy_matrices():
    rng = np.random.default_rng(3)
    values = _random_values(rng, 1)
    args = [values[k][0] for k in s.PARAMETER_NAMES]
    x = rng.normal(size=14)
    u = rng.normal(size=15)
    M = numpy_model.mass_matrix(*args)
    R = numpy_model.damping_matrix(*args)
    K = numpy_model.stiffness_matrix(*args)
    F = numpy_model.force_vector(*args, *u)
    expected = np.concatenate([x[7:], np.linalg.solve(M, F - R @ x[7:] - K @ x[:7])])
    got = np.array(casadi_model.functions()["rhs"](x, u, args))[:, 0]
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_numpy_functions_broadcast_constant_entries():
    args = [1.0] * len(s.PARAMETER_NAMES)
    args[0] = np.array([1.0, 2.0, 3.0])
    M = numpy_model.mass_matrix(*args)
    assert M.shape == (3, 7, 7)
    np.testing.assert_array_equal(M[:, 0, 0], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(M[:, 4, 4], [1.0, 1.0, 1.0])
    assert numpy_model.mass_matrix(*([1.0] * len(s.PARAMETER_NAMES))).shape == (7, 7)
