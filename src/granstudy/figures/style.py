"""The one style of every figure, and the helpers the figure modules share.

- :func:`context`: the seaborn ``ticks`` style and ``paper`` context, tuned for a
  journal page (:data:`COLUMN` = 3.4 in single column, :data:`DOUBLE` = 7.0 in
  double column; 8 pt text, 7 pt legends), DejaVu Sans (shipped with
  matplotlib, so every machine draws the same glyphs), TrueType fonts in PDFs.
  Applied with :func:`matplotlib.rc_context`, so importing a figure module
  changes no global state.
- :func:`new_figure`: a :class:`matplotlib.figure.Figure` on the ``agg``
  canvas, not registered with pyplot (nothing to close, nothing shown).
- :func:`save`: PDF and PNG with deterministic metadata, so that the same inputs
  give byte-identical files (no creation date; fixed creator and software).
- Plot helpers that tolerate sparse data (NaN densities, NaN errors of a single
  realization, empty regions) without warnings: :func:`errorbar`, :func:`band`,
  :func:`log_limits`, :func:`extent`, :func:`legend`.
- Formatting of numbers that come from the data: :func:`count`,
  :func:`value_error`, :func:`fmt_range`, :func:`rho_text`.

Reading ``stats.nc`` is :mod:`granstudy.figures.readers`' job.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

import matplotlib as mpl
import numpy as np
import seaborn as sns
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

#: Width of a single journal column (in).
COLUMN = 3.4
#: Width of a double (full-page) column (in).
DOUBLE = 7.0
#: Resolution of the PNGs (dots per inch).
PNG_DPI = 300
#: Text sizes (pt).
FONT_SIZE = 8.0
SMALL_SIZE = 7.0
#: The palette of every figure (colour-blind safe).
PALETTE = "colorblind"
#: Colours of recurring roles, from :data:`PALETTE`.
COLORS = dict(
    zip(
        (
            "bulk",
            "bottom_layer",
            "near_bottom",
            "convex",
            "concave",
            "layer_to_layer",
            "intralayer",
        ),
        [sns.color_palette(PALETTE)[i] for i in (0, 3, 2, 1, 4, 3, 0)],
    )
)
COLORS["prediction"] = (0.1, 0.1, 0.1)
#: Colour of each n_c class (index n_c; the last repeats beyond), the same in every figure.
NC_COLORS = [sns.color_palette(PALETTE)[i] for i in (7, 1, 2, 4, 5, 8, 9, 6)]
#: Colour of the bottom (hard wall) and of the disks.
WALL_COLOR = "0.55"
DISK_FACE = "0.93"
DISK_EDGE = "0.45"

#: PDF metadata: no CreationDate, so that the file depends on its content only.
PDF_METADATA = {"Creator": "granstudy", "CreationDate": None}
#: PNG metadata: a fixed Software entry (matplotlib writes no date into a PNG).
PNG_METADATA = {"Software": "granstudy (matplotlib agg)"}


def rc() -> dict:
    """The rcParams of every figure (seaborn ticks/paper, then the journal sizes)."""
    params: dict = {}
    params.update(sns.axes_style("ticks"))
    params.update(sns.plotting_context("paper"))
    params.update(
        {
            "font.family": "sans-serif",
            "font.sans-serif": ["DejaVu Sans"],
            "mathtext.fontset": "dejavusans",
            "font.size": FONT_SIZE,
            "axes.labelsize": FONT_SIZE,
            "axes.titlesize": FONT_SIZE,
            "axes.titleweight": "bold",
            "axes.titlelocation": "left",
            "axes.titlepad": 3.0,
            "axes.labelpad": 2.0,
            "xtick.labelsize": SMALL_SIZE,
            "ytick.labelsize": SMALL_SIZE,
            "legend.fontsize": SMALL_SIZE,
            "legend.title_fontsize": SMALL_SIZE,
            "legend.frameon": False,
            "legend.handlelength": 1.6,
            "legend.handletextpad": 0.5,
            "legend.borderaxespad": 0.3,
            "legend.labelspacing": 0.3,
            "legend.columnspacing": 1.0,
            "axes.linewidth": 0.7,
            "lines.linewidth": 1.1,
            "lines.markersize": 3.5,
            "lines.markeredgewidth": 0.7,
            "errorbar.capsize": 0.0,
            "xtick.major.width": 0.7,
            "ytick.major.width": 0.7,
            "xtick.minor.width": 0.5,
            "ytick.minor.width": 0.5,
            "xtick.major.size": 3.0,
            "ytick.major.size": 3.0,
            "xtick.minor.size": 1.8,
            "ytick.minor.size": 1.8,
            "xtick.major.pad": 2.0,
            "ytick.major.pad": 2.0,
            "axes.prop_cycle": mpl.cycler(color=sns.color_palette(PALETTE)),
            "patch.force_edgecolor": False,
            "image.cmap": "viridis",
            "figure.dpi": 100,
            "savefig.dpi": PNG_DPI,
            "savefig.bbox": None,
            "pdf.fonttype": 42,
            "ps.fonttype": 42,
            "pdf.compression": 6,
            "svg.hashsalt": "granstudy",
            "svg.fonttype": "none",
            "path.simplify": True,
        }
    )
    return params


@contextmanager
def context() -> Iterator[None]:
    """The figure style for the duration of a ``with`` block (build and save inside it)."""
    with mpl.rc_context(rc()):
        yield


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches with constrained layout, on the agg canvas."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    fig.get_layout_engine().set(w_pad=0.02, h_pad=0.02, wspace=0.03, hspace=0.03)
    return fig


def save(fig: Figure, pdf: str | os.PathLike, png: str | os.PathLike) -> None:
    """Write ``fig`` as a PDF and a PNG (:data:`PNG_DPI`), byte-identical for equal inputs."""
    for path in (pdf, png):
        parent = os.path.dirname(os.fspath(path))
        if parent:
            os.makedirs(parent, exist_ok=True)
    fig.savefig(pdf, format="pdf", metadata=PDF_METADATA)
    fig.savefig(png, format="png", dpi=PNG_DPI, metadata=PNG_METADATA)


# --------------------------------------------------------------------------------------------
# numbers from the data


def count(n: float | xr.DataArray) -> str:
    """An integer count with thousands separators (a thin space), e.g. ``12 345``."""
    return f"{int(n):,}".replace(",", "\u2009")


def value_error(value: float, error: float, decimals: int = 3) -> str:
    """``value(error)`` with the error on the last digit (physics notation), e.g. ``0.514(7)``.

    A NaN or zero error (one realization) gives the value to ``decimals`` places.
    """
    if not math.isfinite(value):
        return "n/a"
    if not (math.isfinite(error) and error > 0):
        return f"{value:.{decimals}f}"
    places = max(0, -math.floor(math.log10(error)))
    digits = round(error * 10**places)
    if digits >= 10:  # 0.0096 -> 0.010: one place fewer
        places, digits = max(0, places - 1), round(error * 10 ** (places - 1))
    places = min(places, 6)
    return f"{value:.{places}f}({digits})"


def fmt_range(lo: float, hi: float) -> str:
    """``lo < h < hi`` in mathtext, numbers as short as they allow."""
    return rf"${lo:g} < h < {hi:g}$"


def rho_text(reg: xr.Dataset) -> str:
    """rho_nc of one region (``region`` selected), two classes a line, for a legend.

    Only the classes with particles; ``no particles`` where there are none.
    """
    parts = [
        rf"$\rho_{int(k)} = {value_error(float(r), float(e), 2)}$"
        for k, r, e, n in zip(
            reg["n_c"].values,
            reg["rho_nc"].values,
            reg["rho_nc_error"].values,
            reg["nc_count"].values,
        )
        if n > 0
    ]
    lines = [", ".join(parts[i : i + 2]) for i in range(0, len(parts), 2)]
    return "\n".join(lines) if lines else "no particles"


def sequential(n: int) -> list:
    """``n`` colours of a sequential palette (viridis), for lines ordered by a parameter."""
    return list(sns.color_palette("viridis", max(n, 1)))


def nc_color(n_c: int):
    """The colour of the class n_c (:data:`NC_COLORS`)."""
    return NC_COLORS[min(int(n_c), len(NC_COLORS) - 1)]


def realizations_note(stats) -> str:
    """``R = ... packings`` from the stats attributes."""
    r = int(stats.attrs.get("n_realizations", 0))
    return f"{count(r)} packing{'s' if r != 1 else ''}"


# --------------------------------------------------------------------------------------------
# plot helpers that survive sparse data


def finite(*arrays: np.ndarray) -> np.ndarray:
    """bool mask: every array finite at that index."""
    mask = np.ones(np.shape(arrays[0]), dtype=bool)
    for a in arrays:
        mask &= np.isfinite(np.asarray(a, dtype=float))
    return mask


def errorbar(ax: Axes, x, y, err=None, *, positive: bool = False, **kwargs):
    """``ax.errorbar`` of the finite points (``positive``: only y > 0, for log axes).

    ``err`` is (n,) symmetric or (2, n) below and above.  NaN errors count as no
    error bar.  Returns the artist (or an empty line when nothing is finite, so that
    the legend entry still exists).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = finite(x, y)
    if positive:
        keep &= y > 0
    label = kwargs.pop("label", None)
    if not keep.any():
        return ax.plot(
            [],
            [],
            label=label,
            **{k: v for k, v in kwargs.items() if k not in ("elinewidth", "capsize", "ecolor")},
        )[0]
    yerr = None
    if err is not None:
        e = np.asarray(err, dtype=float)[..., keep]
        e = np.where(np.isfinite(e), e, 0.0)
        if np.any(e > 0):
            yerr = e
            if positive:  # on a log axis the lower bar stops just above zero
                below, above = (e[0], e[1]) if e.ndim == 2 else (e, e)
                yerr = np.stack([np.minimum(below, 0.999 * y[keep]), above])
    kwargs.setdefault("elinewidth", 0.6)
    return ax.errorbar(x[keep], y[keep], yerr=yerr, label=label, **kwargs)


def band(
    ax: Axes, x, y, err=None, *, positive: bool = False, color=None, alpha: float = 0.25, **kwargs
):
    """A line through the finite points with a shaded +-err band (where err is finite)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = finite(x, y)
    if positive:
        keep &= y > 0
    yy = np.where(keep, y, np.nan)
    (line,) = ax.plot(x, yy, color=color, **kwargs)
    if err is not None:
        e = np.asarray(err, dtype=float)
        ok = keep & np.isfinite(e)
        if ok.any():
            lo = y - e
            if positive:
                lo = np.maximum(lo, 0.05 * y)
            ax.fill_between(
                x,
                np.where(ok, lo, np.nan),
                np.where(ok, y + e, np.nan),
                color=line.get_color(),
                alpha=alpha,
                linewidth=0,
            )
    return line


def log_limits(
    values: Sequence[np.ndarray], floor: float = 1e-4, default: tuple[float, float] = (1e-3, 2.0)
) -> tuple[float, float]:
    """y limits of a log axis enclosing the positive finite values.

    The bottom is the decade below the smallest value, or below ``floor`` if that is
    larger (so that one rare count does not stretch the axis); ``default`` if no value
    is positive.
    """
    pos = np.concatenate([np.asarray(v, dtype=float).ravel() for v in values] or [np.zeros(0)])
    pos = pos[np.isfinite(pos) & (pos > 0)]
    if pos.size == 0:
        return default
    lo = 10 ** math.floor(math.log10(max(pos.min(), floor)) - 0.1)
    hi = 10 ** (math.log10(pos.max()) + 0.25)
    return lo, max(hi, 10 * lo)


def linear_top(values: Sequence[np.ndarray], default: float = 1.0, margin: float = 1.12) -> float:
    """Top of a linear y axis from 0 enclosing the finite values."""
    arr = np.concatenate([np.asarray(v, dtype=float).ravel() for v in values] or [np.zeros(0)])
    arr = arr[np.isfinite(arr)]
    top = float(arr.max()) if arr.size else 0.0
    return margin * top if top > 0 else default


def extent(
    centres: np.ndarray,
    densities: Sequence[np.ndarray],
    bounds: np.ndarray | None = None,
    minimum: float = 1.0,
    pad_bins: int = 1,
) -> float:
    """Right end of an x axis: the last bin where some density is positive, plus ``pad_bins``."""
    centres = np.asarray(centres, dtype=float)
    right = float(bounds[-1, 1]) if bounds is not None else float(centres[-1])
    last = -1
    for d in densities:
        d = np.asarray(d, dtype=float)
        idx = np.nonzero(np.isfinite(d) & (d > 0))[0]
        if idx.size:
            last = max(last, int(idx[-1]))
    if last < 0:
        return max(minimum, right)
    step = float(centres[1] - centres[0]) if centres.size > 1 else 1.0
    end = centres[min(last + pad_bins, centres.size - 1)] + 0.5 * step
    return float(min(right, max(minimum, end)))


def legend(ax: Axes, **kwargs):
    """``ax.legend`` only where some artist has a label (an empty legend warns)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    return ax.legend(handles, labels, **kwargs)


def corner_note(ax: Axes, text: str, loc: str = "upper right", **kwargs) -> None:
    """A small note in a corner of the axes (in axes coordinates)."""
    x = 0.97 if "right" in loc else 0.03
    y = 0.96 if "upper" in loc else 0.04
    ax.text(
        x,
        y,
        text,
        transform=ax.transAxes,
        ha="right" if "right" in loc else "left",
        va="top" if "upper" in loc else "bottom",
        fontsize=SMALL_SIZE,
        **kwargs,
    )


def panel(ax: Axes, letter: str) -> None:
    """Label a panel ``(a)``, ``(b)`` ... at its top left."""
    ax.set_title(f"({letter})", loc="left", fontweight="bold")


__all__ = [
    "COLORS",
    "COLUMN",
    "DOUBLE",
    "PNG_DPI",
    "band",
    "context",
    "corner_note",
    "count",
    "errorbar",
    "extent",
    "finite",
    "fmt_range",
    "legend",
    "linear_top",
    "log_limits",
    "nc_color",
    "new_figure",
    "panel",
    "rc",
    "realizations_note",
    "rho_text",
    "save",
    "value_error",
]
