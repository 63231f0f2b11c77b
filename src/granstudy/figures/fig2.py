"""Figure 2: the number n_c of particles pressing from above governs P(w) near the bottom.

(a) The example packing near the bottom: layer-to-layer forces in one colour,
intralayer forces in another, every other force in grey (bar width
proportional to |F|), and n_c written on each bottom-layer particle.
(b, c) P(w) decomposed into rho_nc P_nc(w) in the bulk (b) and in the bottom
layer (c); rho_nc in the legend.  ``p_w_nc`` is rescaled by the region's mean
weight, so the components add up to the region's P(w), drawn in black.
(d, e) P_1(w) and P_2(w), each rescaled by its own mean weight, bulk against
bottom layer.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from . import network, readers, style
from .decomposition import draw_decomposition, side_legend

#: Height of panel (a)'s view, in units of the packing width (at least MIN_VIEW_HEIGHT d).
NEAR_ASPECT = 0.25
MIN_VIEW_HEIGHT = 4.0
#: Views at least this wide (d) have their legend above the panel, narrower ones beside it.
WIDE_VIEW = 16.0
#: Colour of the forces that are neither layer-to-layer nor intralayer.
OTHER_FORCE = "0.68"
#: Fill of the bottom-layer disks.
LAYER_FACE = "#f6dcc6"
#: The n_c classes compared in (d) and (e).
COMPARED = (1, 2)


def draw_bottom_network(ax: Axes, example: xr.Dataset) -> None:
    """Panel (a): the packing near the bottom, forces by class, n_c on the bottom layer."""
    width = network.width_of(example)
    xlim = (0.0, width)
    zlim = (-0.6, -0.6 + max(NEAR_ASPECT * width, MIN_VIEW_HEIGHT))
    layer = example["bottom_layer"].values.astype(bool)
    faces = np.where(layer, LAYER_FACE, style.DISK_FACE)
    colors = {
        "layer_to_layer": style.COLORS["layer_to_layer"],
        "intralayer": style.COLORS["intralayer"],
    }
    network.draw_packing(
        ax,
        example,
        xlim,
        zlim,
        facecolors=faces,
        colors=colors,
        default_color=OTHER_FORCE,
        max_width=0.3,
        ylabel=r"$h$ ($d$)" if not network.is_arcs(example) else r"$z$ ($d$)",
    )
    network.label_particles(
        ax,
        example,
        layer,
        example["n_c"].values,
        xlim,
        zlim,
        fontsize=style.SMALL_SIZE - 0.5,
        fontweight="bold",
        path_effects=[patheffects.withStroke(linewidth=1.6, foreground=LAYER_FACE)],
    )
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=6, integer=True, steps=[1, 2, 5, 10]))
    handles = [
        Line2D([], [], color=colors["layer_to_layer"], linewidth=2.0, label="layer-to-layer force"),
        Line2D([], [], color=colors["intralayer"], linewidth=2.0, label="intralayer force"),
        Line2D([], [], color=OTHER_FORCE, linewidth=2.0, label="other force"),
        Patch(
            facecolor=LAYER_FACE,
            edgecolor=style.DISK_EDGE,
            linewidth=0.4,
            label=r"bottom layer (number: $n_c$)",
        ),
    ]
    if width >= WIDE_VIEW:  # above the panel, right-aligned, in one row
        ax.legend(
            handles=handles,
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncol=4,
            borderaxespad=0.1,
            handlelength=1.4,
        )
    else:  # a narrow panel: beside it
        ax.legend(
            handles=handles,
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            borderaxespad=0.0,
            handlelength=1.4,
        )


def w_extent(stats: xr.Dataset) -> float:
    """One w range for panels (b) to (e): wherever any of their densities is positive."""
    curves = []
    for name in ("bulk", "bottom_layer"):
        reg = readers.region(stats, name)
        if reg is not None:
            curves.append(reg["p_w"].values)
            curves.extend(
                reg["p_w_nc_own"].sel(n_c=k).values for k in COMPARED if k in stats["n_c"].values
            )
    return style.extent(stats["w"].values, curves, stats["w_bounds"].values, minimum=2.0)


def draw_own(ax: Axes, stats: xr.Dataset, k: int, ranges: str, w_max: float) -> None:
    """P_k(w) rescaled by its own mean, bulk (open circles) against bottom layer (dots)."""
    w = stats["w"].values
    curves = []
    for name, label, filled in (
        ("bulk", f"bulk {ranges}", False),
        ("bottom_layer", "bottom layer", True),
    ):
        reg = readers.region(stats, name)
        if reg is None or k not in stats["n_c"].values:
            continue
        cls = reg.sel(n_c=k)
        y = cls["p_w_nc_own"].values
        curves.append(y)
        colour = style.COLORS[name]
        style.errorbar(
            ax,
            w,
            y,
            cls["p_w_nc_own_error"].values,
            fmt="-o",
            markersize=3.0,
            linewidth=0.8,
            color=colour,
            mfc=colour if filled else "white",
            label=f"{label}  ({style.count(cls['nc_count'])})",
        )
    ax.set_xlim(0.0, w_max)
    ax.set_ylim(0.0, style.linear_top(curves, margin=1.05))
    ax.set_xlabel(rf"$w = W/\langle W\rangle_{{n_c = {k}}}$")
    ax.set_ylabel(rf"$P_{k}(w)$")
    side_legend(
        ax,
        rf"$n_c = {k}$, own mean"
        "\n"
        f"{style.realizations_note(stats)}\n(particles)",
    )


def make(stats: list[xr.Dataset], examples: list[xr.Dataset], pdf: str, png: str) -> None:
    """Figure 2 of one scenario (``stats[0]``, ``examples[0]``) to ``pdf`` and ``png``."""
    (st,), (ex,) = stats, examples
    bulk = style.fmt_range(*readers.range_attr(st, "bulk_range", (10.0, 30.0)))
    classes = readers.nc_classes(st, ["bulk", "bottom_layer"])
    with style.context():
        fig = style.new_figure(style.DOUBLE, 6.2)
        top, rest = fig.subfigures(2, 1, height_ratios=[1.0, 2.15])
        ax_a = top.add_subplot()
        (ax_b, ax_c), (ax_d, ax_e) = rest.subplots(2, 2)
        draw_bottom_network(ax_a, ex)
        w_max = w_extent(st)
        draw_decomposition(ax_b, st, "bulk", f"bulk {bulk}", classes, w_max)
        draw_decomposition(ax_c, st, "bottom_layer", "bottom layer", classes, w_max)
        for ax, k in zip((ax_d, ax_e), COMPARED):
            draw_own(ax, st, k, bulk, w_max)
        for ax, letter in zip((ax_a, ax_b, ax_c, ax_d, ax_e), "abcde"):
            style.panel(ax, letter)
        style.save(fig, pdf, png)


__all__ = ["make"]
