"""The MIMO frequency response and the state-space export against single-input FRFs
and the resolvent ``C (i w I - A)^-1 B + D`` computed here."""

from __future__ import annotations

import numpy as np
import pytest

import suspension as s
from suspension import InputError, Parameters
from suspension.solvers.frf import frf_matrix
from suspension.model.lti import to_statespace

F = np.array([0.3, 1.0, 4.0, 11.0])


def _resolvent(sys, w):
    n = sys.A.shape[0]
    return sys.C @ np.linalg.solve(1j * w * np.eye(n) - sys.A, sys.B) + sys.D


@pytest.mark.parametrize("p", [Parameters.paper().replace(K_arb_d=2e5),
                               Parameters.paper().with_seat()])
def test_matrix_columns_are_the_single_input_responses(p):
    r = frf_matrix(p, F)
    assert r.H.shape == (F.size, len(p.dof_names), len(p.load_names))
    for j, name in enumerate(p.load_names):
        np.testing.assert_allclose(r.H[:, :, j], s.frf(p, F, load={name: 1.0}).H, rtol=1e-12,
                                   atol=1e-20)
    road = frf_matrix(p, F, inputs="road", output="acceleration")
    for j, name in enumerate(road.input_names):
        single = s.frf(p, F, road={name: 1.0}, output="acceleration").H
        np.testing.assert_allclose(road.H[:, :, j], single, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("outputs", ["displacement", "velocity", "acceleration"])
def test_state_space_reproduces_the_frequency_response(outputs):
    p = Parameters.paper().replace(K_arb_t=1e5)
    sys = to_statespace(p, outputs=outputs)
    H = frf_matrix(p, F, output=outputs).H
    for k, f in enumerate(F):
        np.testing.assert_allclose(_resolvent(sys, 2 * np.pi * f), H[k], rtol=1e-8,
                                   atol=1e-12 * np.abs(H[k]).max())
    road = to_statespace(p, inputs="road")
    Hr = frf_matrix(p, F, inputs="road").H
    for k, f in enumerate(F):
        w = 2 * np.pi * f
        G = _resolvent(road, w)  # inputs [z0 (4), dz0 (4)]: a harmonic road has dz0 = i w z0
        np.testing.assert_allclose(G[:, :4] + 1j * w * G[:, 4:], Hr[k], rtol=1e-8,
                                   atol=1e-12 * np.abs(Hr[k]).max())


def test_state_space_shapes_names_and_errors():
    q = Parameters.paper().with_seat()
    sys = to_statespace(q, outputs="state")
    assert sys.A.shape == (16, 16) and sys.B.shape == (16, 8) and sys.C.shape == (16, 16)
    ds = frf_matrix(q, F).to_xarray()
    assert list(ds["input"].values)[-1] == "F_seat" and ds["H_real"].dims == ("frequency",
                                                                             "dof", "input")
    assert np.iscomplexobj(frf_matrix(q, F).to_xarray(complex_values=True)["H"].values)
    with pytest.raises(InputError, match="inputs is 'wind'"):
        to_statespace(q, inputs="wind")
    with pytest.raises(InputError, match="one parameter set"):
        to_statespace(q.replace(K_dd=[1e5, 2e5]))
    with pytest.raises(InputError, match="outputs is 'jerk'"):
        to_statespace(q, outputs="jerk")
    with pytest.raises(InputError, match="inputs is 'road surface'"):
        frf_matrix(q, F, inputs="road surface")
