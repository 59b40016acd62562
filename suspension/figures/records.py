"""Figures of measured records and road profiles (matplotlib, headless), in the
conventions of :mod:`suspension.figures.plots`: each function returns a figure."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from suspension.figures.plots import _pyplot, log_axes
from suspension.ride.road import ISO8608_GD0, N0


def profile_classification(results: Sequence):
    """Displacement PSD of each classified track (Welch, its one-third-octave band
    means and the fitted ``Gd(n0) (n / n0)^-w``) over the ISO 8608 class limits
    (``w = 2``)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5))
    n = np.geomspace(0.005, 10.0, 50)
    names = list(ISO8608_GD0)
    for k, c in enumerate(names):  # class limits at 2 Gd0 (upper) and Gd0 / 2 (lower)
        lo, hi = ISO8608_GD0[c] / 2, ISO8608_GD0[c] * 2
        ax.fill_between(n, lo * (n / N0) ** -2, hi * (n / N0) ** -2,
                        color="0.93" if k % 2 else "0.86", lw=0, zorder=0)
        ax.text(7.0, ISO8608_GD0[c] * (7.0 / N0) ** -2, c, fontsize=8, va="center",
                color="0.35", clip_on=True)
    for r in results:
        line, = ax.plot(r.n_cpm, r.psd_m3, lw=0.5, alpha=0.45)
        ax.plot(r.band_n_cpm, r.band_psd_m3, "o", ms=3.5, color=line.get_color(),
                label=f"{r.track}: class {r.road_class}, Gd(n0) = {1e6 * r.gd0_m3:.4g}e-6 m^3 "
                      f"(+-{100 * r.gd0_rel_se:.1g} %), w = {r.waviness:.2f}")
        nb = np.geomspace(*r.fitted_band_cpm, 20)
        ax.plot(nb, r.fitted_psd_m3(nb), "-", lw=1.6, color=line.get_color())
    log_axes(ax)
    ax.set_xlim(0.005, 10.0)
    low = min(float(np.min(r.band_psd_m3)) for r in results) if results else 1e-9
    high = max(float(np.max(r.band_psd_m3)) for r in results) if results else 1.0
    ax.set_ylim(low / 30, high * 30)
    ax.axvspan(0.011, 2.83, color="tab:blue", alpha=0.04, lw=0)
    ax.set_xlabel("spatial frequency n (cycles/m)")
    ax.set_ylabel("displacement PSD Gd(n) (m^3)")
    ax.set_title("ISO 8608 classification (shaded: classes A-H, w = 2)", fontsize=10)
    ax.grid(alpha=0.3, which="major")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def record_measures(record, result):
    """Each axis of an evaluated record: the weighted running RMS (1 s) with its
    maximum MTVV and the weighted RMS a_w."""
    plt = _pyplot()
    axes = list(result.axes)
    fig, panels = plt.subplots(len(axes), 1, figsize=(8, 1.9 + 1.6 * len(axes)), sharex=True,
                               squeeze=False)
    for ax, name in zip(panels[:, 0], axes):
        r = result.axes[name]
        t0 = record.t_s[0] + (record.t_s.size - round(r.duration_s * r.fs_hz)) / r.fs_hz
        ax.plot(t0 + r.running_t_s, r.running_rms, lw=1.0, label="running RMS, 1 s")
        ax.axhline(float(r.a_w), color="k", lw=0.8, ls="--", label=f"a_w = {float(r.a_w):.3g}")
        k = int(np.argmax(r.running_rms))
        ax.plot(t0 + r.running_t_s[k], r.running_rms[k], "v", color="tab:red",
                label=f"MTVV = {float(r.mtvv):.3g}, VDV = {float(r.vdv):.3g}")
        ax.set_ylabel(f"{name}, {r.weighting}\n({r.unit})", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    panels[-1, 0].set_xlabel("time (s)")
    fig.suptitle(f"ISO 2631-1 {result.evaluation} at the {result.location}: a_v = "
                 f"{float(result.a_v_mps2):.3g} m/s^2", fontsize=10)
    fig.tight_layout()
    return fig


__all__ = ["profile_classification", "record_measures"]
