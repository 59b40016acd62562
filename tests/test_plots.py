"""The figures, read back from the matplotlib Figure objects: axis labels, limits,
plotted data and legends (issue 16)."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg", force=True)

import suspension as s  # noqa: E402
from suspension.figures import plots
from suspension.study import frf as study_frf  # noqa: E402
from suspension.study import sensitivity as study_sensitivity  # noqa: E402
from suspension.study.common import Study, release_parameters  # noqa: E402
from suspension.analyses.contract import UNIT_OF  # noqa: E402
from suspension.sensitivity.sobol import Indices, SobolResult  # noqa: E402


def _axis_of(fig, dof):
    """The axis whose title names ``dof`` (the figures title panels ``words (dof)``)."""
    found = [ax for ax in fig.axes if f"({dof})" in ax.get_title()]
    assert len(found) == 1, [ax.get_title() for ax in fig.axes]
    return found[0]


def _texts(ax):
    return " ".join(t.get_text() for t in ax.texts)


# -- 1: units of the FRF panels ------------------------------------------------------

def test_frf_curves_label_each_panel_in_its_dofs_units():
    freqs = np.geomspace(0.5, 20.0, 30)
    r = s.frf(s.Parameters.paper(), freqs, load=s.PAPER_LOAD, output="velocity")
    fig = plots.frf_curves(r)
    words = {plots.DOF_WORDS[d]: d for d in r.dof_names}
    for ax in fig.axes:
        dofs = {words[line.get_label()] for line in ax.get_lines()}
        kinds = {UNIT_OF[d] for d in dofs}
        assert len(kinds) == 1  # one panel, one kind of DOF
        unit = kinds.pop()
        label = ax.get_ylabel()
        assert f"({unit}/" in label and "s" in label
        if unit == "rad":
            assert "m/" not in label
    plots._pyplot().close(fig)


# -- 2: all six scalar quantities on the Sobol' bar chart ------------------------------

def test_the_studys_sobol_bar_chart_shows_every_scalar_quantity(monkeypatch):
    import suspension.sensitivity.sobol as sensitivity

    figures, results = {}, []
    monkeypatch.setattr(study_sensitivity, "figure", lambda target, stem, plot, *a, **k:
                        figures.update({stem: plot(*a, **k)}))
    monkeypatch.setattr(study_sensitivity, "netcdf", lambda target, ds, name: None)
    real = sensitivity.sobol_indices

    def keep(*args, **kwargs):
        results.append(real(*args, **kwargs))
        return results[-1]

    monkeypatch.setattr(sensitivity, "sobol_indices", keep)
    study_sensitivity.section(Study(target=None, n=1, seed=1, progress=False,
                                    log=lambda *a: None), n_base=32)
    (r,) = results
    scalars = {q for q, ix in r.indices.items() if ix.ST.ndim == 1}
    assert len(scalars) == 6
    fig = figures["sensitivity_bars"]
    shown = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert sorted(shown) == sorted(scalars)
    for ax in fig.axes:  # each shown panel holds its bars, empty grid cells nothing
        assert (len(ax.patches) > 0) == bool(ax.get_title())
    for fig in figures.values():
        plots._pyplot().close(fig)


# -- 3: one colour per variable across the Sobol'-against-frequency panels -------------

def _synthetic_sobol() -> SobolResult:
    """Two curves whose rankings differ: K_dd > R_dd > Kn_dd > Rn_dd on the first,
    the reverse on the second."""
    f = np.geomspace(0.1, 30.0, 20)
    levels = np.array([0.8, 0.6, 0.4, 0.2])
    ones = np.ones((4, f.size))

    def ix(order):
        st = levels[order][:, None] * ones
        return Indices(S1=0.5 * st, S1_conf=0 * st, ST=st, ST_conf=0 * st, coords=f)

    return SobolResult(variables=("K_dd", "R_dd", "Kn_dd", "Rn_dd"),
                       indices={"frf:u_dd": ix(np.array([0, 1, 2, 3])),
                                "frf:u_ss": ix(np.array([3, 2, 1, 0]))},
                       n_base=32, confidence=0.95, seed=1)


def test_sobol_against_frequency_keeps_one_colour_per_variable_and_one_legend():
    r = _synthetic_sobol()
    fig = plots.sobol_vs_frequency(r, ["frf:u_dd", "frf:u_ss"], top=3)
    colours: dict[str, set] = {}
    per_panel = []
    for ax in fig.axes:
        names = set()
        for line in ax.get_lines():
            v = line.get_label().split()[0]
            names.add(v)
            colours.setdefault(v, set()).add(matplotlib.colors.to_hex(line.get_color()))
        per_panel.append(names)
        assert ax.get_legend() is None  # no legend per panel
    assert per_panel[0] & per_panel[1]  # the check means something: shared variables
    assert all(len(c) == 1 for c in colours.values()), colours
    hexes = [next(iter(c)) for c in colours.values()]
    assert len(set(hexes)) == len(hexes)  # different variables, different colours
    assert len(fig.legends) == 1
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    for v in colours:
        assert any(text.startswith(v + " ") or text == v for text in legend), legend
    handles = {t.get_text().split()[0]: matplotlib.colors.to_hex(h.get_color())
               for t, h in zip(fig.legends[0].get_texts(), fig.legends[0].legend_handles)}
    for v, c in colours.items():
        assert handles[v] == next(iter(c))
    plots._pyplot().close(fig)


# -- 4: Figs. 7-8 on the scale of Figs. 5-6, with their band --------------------------

@pytest.fixture(scope="module")
def frf_studies():
    freqs = np.geomspace(0.1, 30.0, 60)
    analysis = s.FrequencyAnalysis(freqs)
    r5 = s.monte_carlo(s.ProbabilisticModel.paper(0.05), analysis, 40, seed=1, progress=False)
    high = {label: s.monte_carlo(m, analysis, 40, seed=1, progress=False)
            for label, m in study_frf.damping_readings().items()}
    return r5, high


def test_figs_7_8_share_the_axes_of_figs_5_6_and_show_their_band(monkeypatch, frf_studies):
    r5, high = frf_studies
    figures = {}
    monkeypatch.setattr(study_frf, "figure", lambda target, stem, plot, *a, **k:
                        figures.update({stem: plot(*a, **k)}))
    ctx = Study(target=None, n=40, seed=1, progress=False, log=lambda *a: None,
                results={"r5": r5, "high": high})
    study_frf.section(ctx)
    reference = {"u_dd": _axis_of(figures["fig5_frf_front"], "u_dd"),
                 "u_ss": _axis_of(figures["fig6_frf_plate"], "u_ss")}
    for (stem, dof), r in [(("fig7a_frf_front", "u_dd"), list(high.values())[0]),
                           (("fig7b_frf_front", "u_dd"), list(high.values())[1]),
                           (("fig8a_frf_plate", "u_ss"), list(high.values())[0]),
                           (("fig8b_frf_plate", "u_ss"), list(high.values())[1])]:
        ax = _axis_of(figures[stem], dof)
        assert ax.get_ylim() == pytest.approx(reference[dof].get_ylim())
        assert ax.get_xlim() == pytest.approx(reference[dof].get_xlim())
        k = r.components.index(dof)
        lo, hi = ax.get_ylim()  # nothing of either study is cut off
        for res in (r, r5):
            kk = res.components.index(dof)
            assert lo <= res.band_low[:, kk].min() and res.band_high[:, kk].max() <= hi
        # the delta = 0.05 band is drawn, with its own legend entry
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any("delta = 0.05" in text for text in legend), legend
        kr = r5.components.index(dof)
        bands = [p for p in ax.collections
                 if "delta = 0.05" in p.get_label()]
        assert len(bands) == 1
        y = bands[0].get_paths()[0].vertices[:, 1]
        assert y.min() == pytest.approx(r5.band_low[:, kr].min())
        assert y.max() == pytest.approx(r5.band_high[:, kr].max())
        assert bands[0].get_alpha() < 0.5  # faint: behind the study's own band
        assert r.band_high[:, k].max() > 0  # (the figure's own band is there too)
    for fig in figures.values():
        plots._pyplot().close(fig)


# -- 5: Fig. 2's roll panel is not round-off noise -----------------------------------

def test_a_dof_that_does_not_move_is_a_flat_line_with_a_note():
    t = np.linspace(0.0, 1.0, 1001)
    ours = s.transient(release_parameters(), t).U
    k_roll, k_pitch = 5, 6
    assert 0 < np.abs(ours[:, k_roll]).max() < 1e-12  # symmetric in roll: round-off
    theirs = ours * (1 + 1e-4)
    fig = plots.transient_comparison(t, ours, theirs)
    roll, pitch = _axis_of(fig, "phi_xx"), _axis_of(fig, "phi_yy")
    for line in roll.get_lines():
        np.testing.assert_array_equal(line.get_ydata(), 0.0)
    assert "identically zero by symmetry (|phi_xx| <" in _texts(roll)
    # the rule: below 1e-9 of the largest translation
    bound = 1e-9 * np.abs(ours[:, :5]).max()
    assert f"{bound:.0e}" in _texts(roll)
    np.testing.assert_array_equal(pitch.get_lines()[0].get_ydata(), ours[:, k_pitch])
    assert "identically zero" not in _texts(pitch)
    plots._pyplot().close(fig)
    # a platform released with some roll keeps its roll curve
    rolled = s.transient(release_parameters(), t,
                         U0=np.array([0, 0, 0, 0, 0, 1e-3, 0.0])).U
    fig = plots.transient_comparison(t, rolled, None)
    roll = _axis_of(fig, "phi_xx")
    np.testing.assert_array_equal(roll.get_lines()[0].get_ydata(), rolled[:, k_roll])
    assert "identically zero" not in _texts(roll)
    plots._pyplot().close(fig)


def test_modal_histograms_draw_every_mode_even_one_that_does_not_scatter():
    """Found by the docs gallery: a seated platform has 8 modes, and a study with only
    the seat uncertain has modes that do not scatter (hist raised 'Too many bins')."""
    from suspension import ModalAnalysis, ProbabilisticModel, monte_carlo
    from suspension.model.parameters import Parameters

    p = Parameters.paper().with_seat()
    r = monte_carlo(ProbabilisticModel(p, {"K_seat": 0.1}), ModalAnalysis(variant=p.variant),
                    50, seed=1, keep_responses=True, progress=False)
    fig = plots.modal_histograms(r)
    assert len(fig.axes) == 8
    assert sum(bool(ax.patches) for ax in fig.axes) == 8  # each mode drawn
    plots._pyplot().close(fig)


def test_log_axes_label_their_ticks_as_plain_text_with_the_same_values():
    """No tick label of a log axis goes through mathtext ('$'), and each says what
    matplotlib's own label says (10^k as 10 with a superscript k)."""
    import matplotlib.ticker as mticker

    plt = plots._pyplot()
    fig, (ours, theirs) = plt.subplots(1, 2)
    for ax in (ours, theirs):
        ax.plot([0.1, 30.0], [1e-9, 2e-6])
    plots.log_axes(ours)
    theirs.set_xscale("log")
    theirs.set_yscale("log")
    fig.canvas.draw()
    for axis in ("xaxis", "yaxis"):
        a = [t.get_text() for t in getattr(ours, axis).get_ticklabels(which="both")]
        b = [t.get_text() for t in getattr(theirs, axis).get_ticklabels(which="both")]
        assert a and not any("$" in t for t in a)
        assert a == [plots.plain_power(t) for t in b]
        assert any(t for t in b if t.startswith("$"))  # matplotlib's are mathtext
    assert "10⁻⁷" in [t.get_text() for t in ours.yaxis.get_ticklabels()]
    plt.close(fig)
