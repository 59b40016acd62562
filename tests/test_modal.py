"""modes(): closed forms in limits, orthogonality, damping, labels."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import asymmetric
from suspension import Parameters, matrices
from suspension.solvers.modal import modes

CORNERS = ("dd", "di", "td", "ti")


def _symmetric(**changes) -> Parameters:
    """Equal corners, e_d = e_t: heave, roll and pitch decouple."""
    return Parameters.paper().replace(e_d=1.0, e_t=1.0, **changes)


def test_in_phase_heave_is_a_quarter_car():
    """Two-mass quarter car (m_u, m_s = M_s/4, K, Kn): roots of
    m_u m_s w^4 - (m_s (K + Kn) + m_u K) w^2 + K Kn = 0."""
    p = _symmetric()
    mu, ms, k, kn = p.M_dd, p.M_s / 4, p.K_dd, p.Kn_dd
    w2 = np.roots([mu * ms, -(ms * (k + kn) + mu * k), k * kn])
    quarter = np.sort(np.sqrt(w2)) / (2 * np.pi)
    f = modes(p).freqs_hz
    for fq in quarter:
        assert np.min(np.abs(f - fq)) < 1e-10 * fq


def test_rigid_plate_on_four_springs():
    """Massless corners: the plate sits on four series springs k = K Kn / (K + Kn)."""
    p = _symmetric(**{f"M_{c}": 1e-4 for c in CORNERS}, b_dd=0.9, b_di=0.9, b_td=0.9, b_ti=0.9)
    k = p.K_dd * p.Kn_dd / (p.K_dd + p.Kn_dd)
    expected = {
        "plate heave": np.sqrt(4 * k / p.M_s),
        "plate roll": np.sqrt(4 * k * 0.9**2 / p.I_xx),
        "plate pitch": np.sqrt(4 * k * 1.0**2 / p.I_yy),
    }
    m = modes(p)
    for label, w in expected.items():
        j = list(m.labels).index(label)
        assert m.freqs_hz[j] == pytest.approx(w / (2 * np.pi), rel=1e-6)
    # the wheel hop of a massless corner tends to sqrt((K + Kn) / m)
    assert m.freqs_hz[-1] == pytest.approx(np.sqrt((p.K_dd + p.Kn_dd) / 1e-4) / (2 * np.pi), rel=1e-6)


def test_mass_normalised_and_orthogonal():
    p = asymmetric(np.random.default_rng(3), n=4)
    m = modes(p)
    M, R, K = matrices(p)
    for i in range(4):
        phi = m.shapes[i]
        np.testing.assert_allclose(phi.T @ M[i] @ phi, np.eye(7), atol=1e-10)
        np.testing.assert_allclose(phi.T @ K[i] @ phi, np.diag((2 * np.pi * m.freqs_hz[i]) ** 2),
                                   rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(m.kinetic_fractions.sum(axis=1), 1.0)
    assert np.all(np.diff(m.freqs_hz, axis=1) >= 0)


def test_stiffness_proportional_damping_closed_form():
    """R = alpha K: each mode keeps its shape and has zeta_j = alpha w_j / 2."""
    alpha = 2e-3
    base = Parameters.paper()
    p = base.replace(**{f"R_{c}": alpha * base.K_dd for c in CORNERS},
                     **{f"Rn_{c}": alpha * base.Kn_dd for c in CORNERS})
    m = modes(p)
    w = 2 * np.pi * m.freqs_hz
    zeta = alpha * w / 2
    lam = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
    for lj in lam:
        assert np.min(np.abs(m.eigenvalues - lj)) < 1e-8 * abs(lj)
    for zj in zeta:
        assert np.min(np.abs(m.damping_ratios - zj)) < 1e-8


def test_paper_labels():
    m = modes(Parameters.paper())
    assert list(m.labels[:3]) == ["plate heave", "plate pitch", "plate roll"]
    assert all("axle" in s or "wheel hop" in s for s in m.labels[3:])
    # front and rear in-phase axle hops are recognised
    assert {"front axle hop", "rear axle hop"} <= set(m.labels)


def test_batched_shapes_and_xarray():
    p = asymmetric(np.random.default_rng(0), n=5)
    m = modes(p)
    assert m.freqs_hz.shape == (5, 7) and m.shapes.shape == (5, 7, 7)
    assert m.eigenvalues.shape == (5, 14) and m.labels.shape == (5, 7)
    ds = m.to_xarray()
    assert ds["freqs_hz"].dims == ("sample", "mode")


@pytest.mark.parametrize("alpha", [2e-3, 5e-2])
def test_damped_modes_pair_with_undamped_ones(alpha):
    """R = alpha K keeps the undamped shapes: zeta_j = alpha w_j / 2 for mode j, in the
    undamped order, underdamped (alpha = 2e-3) or with the wheel hop overdamped
    (alpha = 5e-2: zeta = 1.56 from the two real eigenvalues, sqrt(l1 l2) = w)."""
    base = Parameters.paper()
    p = base.replace(**{f"R_{c}": alpha * base.K_dd for c in CORNERS},
                     **{f"Rn_{c}": alpha * base.Kn_dd for c in CORNERS})
    m = modes(p)
    w = 2 * np.pi * m.freqs_hz
    np.testing.assert_allclose(m.mode_damping_ratios, alpha * w / 2, rtol=1e-7)
    np.testing.assert_allclose(m.mode_natural_freqs_hz, m.freqs_hz, rtol=1e-7)
    zeta = alpha * w / 2
    expected_fd = np.where(zeta < 1, m.freqs_hz * np.sqrt(np.abs(1 - zeta**2)), 0.0)
    np.testing.assert_allclose(m.mode_damped_freqs_hz, expected_fd, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(m.mode_mac, 1.0, atol=1e-9)
    assert (alpha * w / 2 > 1).any() == (alpha > 0.04)


def test_pairing_on_asymmetric_platforms_is_by_shape():
    m = modes(asymmetric(np.random.default_rng(6), n=3))
    assert m.mode_damping_ratios.shape == (3, 7)
    assert np.all(m.mode_mac > 0.5)
    # the paired eigenvalues are eigenvalues of the state matrix
    for i in range(3):
        for j in range(7):
            if m.mode_damping_ratios[i, j] < 1:
                lam = 2 * np.pi * m.mode_natural_freqs_hz[i, j] * (
                    -m.mode_damping_ratios[i, j] + 1j * np.sqrt(1 - m.mode_damping_ratios[i, j] ** 2))
                assert np.min(np.abs(m.eigenvalues[i] - lam)) < 1e-8 * abs(lam)


def test_natural_frequencies_alone_are_the_modes_frequencies_to_the_bit():
    from suspension import ProbabilisticModel
    from suspension.solvers.modal import modes, natural_frequencies
    from suspension.uncertainty.nonparametric import NonparametricModel

    p = ProbabilisticModel.paper(0.2).sample(64, seed=4)
    np.testing.assert_array_equal(natural_frequencies(p), modes(p).freqs_hz)
    # sampled matrices (a full M): the Cholesky route
    model = NonparametricModel(ProbabilisticModel.paper(0.0).mean, delta_M=0.1, delta_K=0.1)
    samples = model.realise(np.empty((16, 0)), 0, 16, 3)
    np.testing.assert_array_equal(natural_frequencies(samples), modes(samples).freqs_hz)
