"""The decomposition of P(w) by n_c, a panel figures 2 and 7 share.

rho_nc P_nc(w) for every n_c class of a region, with bootstrap errors, and their sum
P(w) (``p_w_nc`` is rescaled by the region's mean weight, so the components add up to
the region's P(w)); rho_nc in the legend.
"""

from __future__ import annotations

import xarray as xr
from matplotlib.axes import Axes

from . import readers, style


def side_legend(ax: Axes, title: str) -> None:
    """The panel's legend beside it, at its top right, under ``title``."""
    style.legend(
        ax,
        loc="upper left",
        bbox_to_anchor=(1.02, 1.0),
        title=title,
        alignment="left",
        borderaxespad=0.0,
    )


def draw_decomposition(
    ax: Axes, stats: xr.Dataset, name: str, title: str, classes: list[int], w_max: float
) -> None:
    """rho_nc P_nc(w) for every n_c class of region ``name``, and their sum P(w)."""
    w = stats["w"].values
    reg = readers.region(stats, name)
    curves = []
    if reg is not None:
        for k in classes:
            cls = reg.sel(n_c=k)
            if int(cls["nc_count"]) == 0:
                continue
            rho = float(cls["rho_nc"])
            y = rho * cls["p_w_nc"].values
            curves.append(y)
            label = rf"$n_c = {k}$: $\rho = {style.value_error(rho, float(cls['rho_nc_error']))}$"
            style.errorbar(
                ax,
                w,
                y,
                rho * cls["p_w_nc_error"].values,
                fmt="-o",
                markersize=2.2,
                linewidth=0.9,
                color=style.nc_color(k),
                label=label,
            )
        curves.append(reg["p_w"].values)
        style.band(
            ax,
            w,
            reg["p_w"].values,
            reg["p_w_error"].values,
            color="k",
            linewidth=1.3,
            label=r"$P(w)$, all",
            zorder=4,
        )
        count = style.count(reg["region_count"])
    else:
        count = "0"
    ax.set_xlim(0.0, w_max)
    ax.set_ylim(0.0, style.linear_top(curves, margin=1.05))
    ax.set_xlabel(r"$w = W/\langle W\rangle$")
    ax.set_ylabel(r"$\rho_{n_c} P_{n_c}(w)$")
    side_legend(ax, f"{title}\n{style.realizations_note(stats)}\n{count} particles")


__all__ = ["draw_decomposition", "side_legend"]
