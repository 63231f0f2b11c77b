"""Figure 7: does the study's picture hold for frictional grains?

From the frictional study's sweeps over Coulomb's coefficient mu (``friction_figure``
in config/friction.yaml): the points of the first sweep (its stats.nc, in the sweep's
order) and the summaries of every listed sweep.

(a, b) P(w) of the bottom layer (a) and of the bulk (b) at mu = 0 and at the
compared mu, with bootstrap errors.
(c) The decomposition sum rho_nc P_nc(w) of the bottom layer at the compared mu
(as figure 2).
(d) P(f) of the bulk contacts at every mu (log scale).
(e, f) rho_1 (e) and rho_2 (f) of the bottom layer of each sweep and of the first
sweep's bulk against mu.
(g, h) The mean coordination number z without rattlers (g) and the fraction of
sliding contacts (h) of the same regions against mu (frictional points only).

The mu axis is linear below 0.01 and logarithmic above (mu = 0 is drawn at 0).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib.axes import Axes

from . import readers, style
from .decomposition import draw_decomposition

#: The mu axis: symmetric-log, linear below this.
LINEAR_BELOW = 0.01
#: The regions whose observables (e)-(h) draw, with their line styles (the bulk of the
#: first sweep only).
MAIN_REGIONS = (("bottom_layer", "-o"), ("bulk", "--s"))


def _mu(ds: xr.Dataset) -> float:
    """The point's Coulomb coefficient (0 for a frictionless point)."""
    return float(ds.attrs.get("friction_mu", 0.0))


def _mu_axis(ax: Axes) -> None:
    ax.set_xscale("symlog", linthresh=LINEAR_BELOW, linscale=0.5)
    ax.set_xlim(-0.002, 14.0)
    ticks = [0.0, 0.01, 0.1, 1.0, 10.0]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.minorticks_off()
    ax.set_xlabel(r"$\mu$")


def _pw(ax: Axes, points: list[xr.Dataset], compared: float, region: str, title: str) -> None:
    """P(w) of ``region`` at mu = 0 and at ``compared``."""
    curves = []
    for ds, color in ((_at(points, 0.0), "k"), (_at(points, compared), style.COLORS["bulk"])):
        if ds is None:
            continue
        reg = readers.region(ds, region)
        if reg is None:
            continue
        curves.append(reg["p_w"].values)
        style.band(
            ax,
            ds["w"].values,
            reg["p_w"].values,
            reg["p_w_error"].values,
            color=color,
            linewidth=1.0,
            label=rf"$\mu = {_mu(ds):g}$, {style.count(reg['region_count'])} particles",
        )
    ax.set_xlim(0.0, 3.0)
    ax.set_ylim(0.0, style.linear_top(curves, margin=1.1))
    ax.set_xlabel(r"$w = W/\langle W\rangle$")
    ax.set_ylabel(r"$P(w)$")
    style.legend(ax, title=title, loc="upper right", fontsize=style.SMALL_SIZE - 1)


def _at(points: list[xr.Dataset], mu: float) -> xr.Dataset | None:
    """The point at ``mu`` (None if the sweep has none)."""
    found = [ds for ds in points if np.isclose(_mu(ds), mu)]
    return found[0] if found else None


def _pf(ax: Axes, points: list[xr.Dataset]) -> None:
    """P(f) of the bulk contacts at every mu."""
    cmap = style.sequential(len(points))
    for k, ds in enumerate(points):
        fs = readers.force_set(ds, "bulk")
        if fs is None:
            continue
        style.errorbar(
            ax,
            ds["f"].values,
            fs["p_f"].values,
            fs["p_f_error"].values,
            positive=True,
            fmt="-",
            linewidth=0.9,
            color=cmap[k],
            label=rf"$\mu = {_mu(ds):g}$",
        )
    ax.set_yscale("log")
    ax.set_xlabel(r"$f = F/\langle F\rangle$ (bulk)")
    ax.set_ylabel(r"$P(f)$")
    style.legend(ax, loc="lower left", ncol=2, fontsize=style.SMALL_SIZE - 1)


def _against_mu(ax: Axes, summaries: list[xr.Dataset], variable: str, pick: dict, label: str):
    """``variable`` (with ``_error``) of the main regions of every summary against mu."""
    for k, summary in enumerate(summaries):
        mu = summary["friction_mu"].values.astype(float)
        for region, fmt in MAIN_REGIONS:
            if region == "bulk" and k > 0:  # the bulk of the first (polydisperse) sweep only
                continue
            if region not in [str(r) for r in summary["region"].values]:
                continue
            sel = {"region": region, **pick}
            y = summary[variable].sel(sel).values.astype(float)
            err = summary[f"{variable}_error"].sel(sel).values.astype(float)
            style.errorbar(
                ax,
                mu,
                y,
                err,
                fmt=fmt,
                markersize=2.5,
                linewidth=0.9,
                color=style.NC_COLORS[1 + k % (len(style.NC_COLORS) - 1)],
                label=f"{summary.attrs.get('base', summary.attrs.get('sweep', '?'))}: {region}",
            )
    _mu_axis(ax)
    ax.set_ylabel(label)


def make(
    points: list[xr.Dataset], summaries: list[xr.Dataset], compared: float, pdf: str, png: str
) -> None:
    """Figure 7 to ``pdf`` and ``png`` (see the module doc)."""
    if not points or not summaries:
        raise ValueError("figure 7 needs the points of a friction sweep and its summary")
    with style.context():
        fig = style.new_figure(style.DOUBLE, 5.0)
        axes = fig.subplots(2, 4)
        (a, b, c, d), (e, f, g, h) = axes
        _pw(a, points, compared, "bottom_layer", "bottom layer")
        _pw(b, points, compared, "bulk", "bulk")
        frictional = _at(points, compared)
        if frictional is not None:
            classes = readers.nc_classes(frictional, ["bottom_layer"])
            draw_decomposition(
                c, frictional, "bottom_layer", rf"bottom layer, $\mu = {compared:g}$", classes, 3.0
            )
            c.get_legend().remove()  # figure 2 sets it beside the panel; here it goes inside
            style.legend(c, loc="upper right", fontsize=style.SMALL_SIZE - 1)
        _pf(d, points)
        _against_mu(e, summaries, "rho_nc", {"n_c": 1}, r"$\rho_1$")
        _against_mu(f, summaries, "rho_nc", {"n_c": 2}, r"$\rho_2$")
        _against_mu(g, summaries, "coordination_number", {}, r"$z$ (no rattlers)")
        _against_mu(h, summaries, "sliding_fraction", {}, "sliding fraction")
        style.legend(e, loc="best", fontsize=style.SMALL_SIZE - 1)
        for ax, letter in zip(axes.flat, "abcdefgh"):
            style.panel(ax, letter)
        style.save(fig, pdf, png)


__all__ = ["make"]
