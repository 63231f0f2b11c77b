"""The Markdown rendering of a sweep summary (:func:`granstudy.analysis.summary.sweep_summary`).

One table per shown region (the bottom layer, the parts of a curved bottom, the
bulk) and one for the bulk forces, one row per point: the packings and particles,
rho_nc, mean n_c, <w^2> (w rescaled within height slices), P(w -> 0) and the
shifts from the first point that stay significant after the Holm correction.
Marks: ``*`` significant after the correction, ``†`` one packing moves the value
by more than its error (named below the table), ``(in n)`` a class present in only
n of the region's packings; counts below :data:`SMALL_COUNT` show their interval.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..sweeps import Sweep
from .tables import format_value, markdown_table

#: Regions the Markdown summary shows (those a point has), in this order.
SHOWN_REGIONS = ("bottom_layer", "bottom_convex", "bottom_concave", "bottom_cusp", "bulk")
#: Counts below this are shown as their 68 % interval rather than value ± error.
SMALL_COUNT = 10
#: Labels of the tested quantities in the tables.
LABELS = {
    "mean_nc": "mean n_c",
    "w2_sliced": "<w^2>",
    "p_w_low": "P(w→0)",
    "f2": "<f^2>",
    "coordination_number": "z",
    "sliding_fraction": "sliding",
}
#: Frictional summaries: the tested quantities each region's table adds.
FRICTION_COLUMNS = ("coordination_number", "sliding_fraction")


def _frictional(summary: xr.Dataset) -> bool:
    """Whether a summary has frictional points (docs/quantities.md#friction)."""
    return "coordination_number" in summary.variables


def _interval(value: float, lower: float, upper: float) -> str:
    """``value [lower, upper]`` with two significant digits of the interval's half-width."""
    half = 0.5 * (upper - lower)
    if not (np.isfinite(half) and half > 0):
        return f"{value:.3f}"
    decimals = min(8, max(0, 1 - math.floor(math.log10(half))))
    fmt = f"{{:.{decimals}f}}"
    shown = "0" if value == 0 else fmt.format(value)
    return f"{shown} [{fmt.format(lower)}, {fmt.format(upper)}]"


def _cell(p: xr.Dataset, q: str, count: float | None = None, packings: float | None = None) -> str:
    """One value with its error or interval and its marks (p: one point, one region)."""
    value, error = float(p[q]), float(p[f"{q}_error"])
    if not np.isfinite(value):
        return "–"
    if count is not None and count < SMALL_COUNT and f"{q}_lower" in p:
        text = _interval(value, float(p[f"{q}_lower"]), float(p[f"{q}_upper"]))
    else:
        text = format_value(value, error)
    if packings is not None and 0 < packings < float(p["region_packings"]):
        text += f" (in {int(packings)})"
    if float(p[f"{q}_p_adjusted"]) < float(p.attrs["significance_level"]):
        text += "*"
    if float(p[f"{q}_influence"]) > 1:
        text += "†"
    return text


def _shifts(entries: list[tuple[str, xr.Dataset]], level: float, floor: float) -> str:
    """The significant shifts of one row (``≥``: the test's resolution), else the smallest p."""
    found = [
        (label, float(p["sigma"]), float(p["p_adjusted"]), float(p["p_value"]))
        for label, p in entries
        if np.isfinite(float(p["p_adjusted"]))
    ]
    if not found:
        return "–"
    significant = [
        f"{label} {'≥' if praw <= floor else ''}{s:.1f}σ"
        for label, s, padj, praw in found
        if padj < level
    ]
    if significant:
        return ", ".join(significant)
    label, _, _, praw = min(found, key=lambda e: e[3])
    return f"none (smallest raw p {praw:.2g}: {label})"


def _tested(p: xr.Dataset, q: str) -> xr.Dataset:
    return xr.Dataset(
        {
            "sigma": p[f"{q}_sigma"],
            "p_adjusted": p[f"{q}_p_adjusted"],
            "p_value": p[f"{q}_p_value"],
        },
        attrs=p.attrs,
    )


def _floor(summary: xr.Dataset) -> float:
    """The smallest p-value the permutation test can give, 1 / (resamples + 1) (and rounding)."""
    return 1.0 / (int(summary.attrs["permutations"]) + 1) * (1 + 1e-9)


def _influence_notes(rows: list[tuple[str, xr.Dataset, list[str]]]) -> list[str]:
    """One line per value flagged †: the packing that moves it and by how much."""
    notes = []
    for where, p, quantities in rows:
        for q in quantities:
            ratio = float(p[f"{q}_influence"])
            if ratio > 1:
                seed = int(p[f"{q}_influence_seed"])
                label = f"rho_{int(p['n_c'])}" if "n_c" in p[q].coords else LABELS[q]
                notes.append(f"- † {where}: seed {seed} moves {label} by {ratio:.2f} errors")
    return notes


def _region_table(flat: xr.Dataset, region: str, sweep: Sweep, n_cs: list[int]) -> list[str]:
    one = flat.sel(region=region)
    level = float(flat.attrs["significance_level"])
    friction = list(FRICTION_COLUMNS) if _frictional(flat) else []
    header = (
        [a.path for a in sweep.axes]
        + ["packings", "particles"]
        + [f"rho_{k}" for k in n_cs]
        + ["mean n_c", "<w^2>", "P(w→0)"]
        + [LABELS[q] for q in friction]
        + ["significant shifts (corrected)"]
    )
    rows, flagged = [], []
    for i in range(one.sizes["point_index"]):
        p = one.isel(point_index=i)
        axes = [_cell_axis(p[a.name].values) for a in sweep.axes]
        where = ", ".join(f"{a.path} {c}" for a, c in zip(sweep.axes, axes))
        rho = []
        for k in n_cs:
            pk = p.sel(n_c=k)
            rho.append(_cell(pk, "rho_nc", float(pk["nc_count"]), float(pk["nc_packings"])))
            flagged.append((where, pk, ["rho_nc"]))
        others = ["mean_nc", "w2_sliced", "p_w_low"]
        flagged.append((where, p, others + friction))
        cells = [_cell(p, "mean_nc"), _cell(p, "w2_sliced")]
        cells.append(_cell(p, "p_w_low", float(p["low_weight_count"])))
        cells += [_cell(p, q) for q in friction]
        shift = "reference" if i == 0 else _row_shifts(p, n_cs, level, _floor(flat), bool(friction))
        rows.append(
            axes + [_int(p["region_packings"].values), _int(p["region_count"].values)] + rho
        )
        rows[-1] += cells + [shift]
    align = ["l"] * len(sweep.axes) + ["r"] * (len(header) - len(sweep.axes) - 1) + ["l"]
    lines = [f"## {region}", "", markdown_table(header, rows, align)]
    notes = _influence_notes(flagged)
    return lines + (notes + [""] if notes else [])


def _force_table(flat: xr.Dataset, sweep: Sweep) -> list[str]:
    one = flat.sel(force_set="bulk")
    level = float(flat.attrs["significance_level"])
    rows, flagged = [], []
    for i in range(one.sizes["point_index"]):
        p = one.isel(point_index=i)
        axes = [_cell_axis(p[a.name].values) for a in sweep.axes]
        where = ", ".join(f"{a.path} {c}" for a, c in zip(sweep.axes, axes))
        flagged.append((where, p, ["f2"]))
        entries = [("<f^2>", _tested(p, "f2"))]
        shift = "reference" if i == 0 else _shifts(entries, level, _floor(flat))
        rows.append(
            axes
            + [_int(p["force_packings"].values), _int(p["force_count"].values), _cell(p, "f2")]
            + [shift]
        )
    header = [a.path for a in sweep.axes] + ["packings", "contacts", "<f^2>", "significant shift"]
    align = ["l"] * len(sweep.axes) + ["r"] * 3 + ["l"]
    notes = _influence_notes(flagged)
    return ["## forces (bulk)", "", markdown_table(header, rows, align)] + notes


def _legend(summary: xr.Dataset) -> list[str]:
    a = summary.attrs
    r = summary["n_realizations"].values
    unc = summary["error_uncertainty"].values
    fewest = int(np.nanmin(r)) if np.isfinite(r).any() else 0
    worst = float(np.nanmax(unc)) if np.isfinite(unc).any() else float("nan")
    friction = []
    if _frictional(summary):
        friction = [
            "Friction: z is the mean coordination number of the region's non-rattlers "
            "(contacts with non-rattlers and the bottom; a rattler has fewer than 2, "
            "recursively), `sliding` the fraction of the region's contacts at the Coulomb "
            f"limit; their shifts are from `{a['friction_reference_point']}`, the first "
            "frictional point (docs/quantities.md#friction).",
            "",
        ]
    return [
        f"Errors: bootstrap over packings; with {fewest} packings an error is itself "
        f"uncertain by about ±{100 * worst:.0f} % (1/sqrt(2(R − 1))). "
        f"Counts below {SMALL_COUNT} show their 68 % Wilson interval, widened for the "
        "clustering of particles in packings; `(in n)`: the class occurs in n of the "
        "region's packings.",
        "",
        f"Shifts: from the first point, by a two-sided permutation test over packings "
        f"({a['permutations']} resamples); p-values Holm-corrected over all "
        f"{a['tests_in_family']} tests of this summary (every region of summary.nc, shown "
        "or not); `*`: significant at the "
        f"family-wise level {a['significance_level']:g}; σ: the two-sided normal equivalent "
        "of the corrected p-value (`≥`: no resample was as extreme, so the test resolves no "
        "more). `†`: leaving out one packing moves the value by more "
        "than its error (the packing is named below the table).",
        "",
        f"<w^2> and P(w→0) take w = W / <W> within height slices of {a['weight_slice']:g} d "
        f"in the bulk (the bottom regions are one layer); P(w→0) is the density of w on "
        f"[0, {a['low_weight']:g}).",
        "",
    ] + friction


def summary_table(summary: xr.Dataset, sweep: Sweep) -> str:
    """Markdown: per shown region, one row per point (see the module doc)."""
    lines = [
        f"# Parameter study `{sweep.name}`",
        "",
        f"Base scenario `{sweep.base}`; axes: "
        + ", ".join(f"`{a.path}`" for a in sweep.axes)
        + f" ({sweep.mode}).",
        "",
    ] + _legend(summary)
    flat = summary.stack(point_index=list(summary["point"].dims))
    n_cs = [
        int(k)
        for k in summary["n_c"].values
        if np.nanmax(summary["rho_nc"].sel(n_c=k).values, initial=0.0) > 0
    ]
    for region in SHOWN_REGIONS:
        if region not in summary["region"].values:
            continue
        if not np.isfinite(flat.sel(region=region)["region_count"].values).any():
            continue
        lines += _region_table(flat, region, sweep, n_cs)
    if "bulk" in summary["force_set"].values:
        lines += _force_table(flat, sweep)
    return "\n".join(lines)


def _row_shifts(
    p: xr.Dataset, n_cs: list[int], level: float, floor: float, friction: bool = False
) -> str:
    """The significant shifts of one point and region (no reference row)."""
    entries = [(f"rho_{k}", _tested(p.sel(n_c=k), "rho_nc")) for k in n_cs]
    quantities = ("mean_nc", "w2_sliced", "p_w_low") + (FRICTION_COLUMNS if friction else ())
    entries += [(LABELS[q], _tested(p, q)) for q in quantities]
    return _shifts(entries, level, floor)


def _where(one: xr.Dataset, i: int, axes: list[str]) -> str:
    """The axis values of point i, as ``axis value, ...``."""
    return ", ".join(f"{a} {_cell_axis(one.isel(point_index=i)[a].values)}" for a in axes)


def study_table(summaries: dict[str, xr.Dataset]) -> str:
    """Markdown: the closing table of a study, one row per sweep and shown region.

    Each row names the first point (the reference) and, for every other point, its
    significant shifts after the Holm correction of that sweep's summary (``none``
    with the smallest raw p-value where there is none).
    """
    header = ["sweep", "region", "packings", "reference", "significant shifts (corrected)"]
    rows = []
    for name, summary in summaries.items():
        flat = summary.stack(point_index=list(summary["point"].dims))
        level, floor = float(summary.attrs["significance_level"]), _floor(summary)
        n_cs = [
            int(k)
            for k in summary["n_c"].values
            if np.nanmax(summary["rho_nc"].sel(n_c=k).values, initial=0.0) > 0
        ]
        axes = [p.replace(".", "_") for p in str(summary.attrs["axes"]).split()]
        for region in SHOWN_REGIONS:
            if region not in summary["region"].values:
                continue
            one = flat.sel(region=region)
            if not np.isfinite(one["region_count"].values).any():
                continue

            cells = [
                _where(one, i, axes)
                + ": "
                + _row_shifts(one.isel(point_index=i), n_cs, level, floor, _frictional(summary))
                for i in range(1, one.sizes["point_index"])
            ]
            packings = one["n_realizations"].values
            rows.append(
                [
                    f"`{name}`",
                    region,
                    _int(np.nanmin(packings)) if np.isfinite(packings).any() else "–",
                    _where(one, 0, axes),
                    "; ".join(cells) or "–",
                ]
            )
    friction = ""
    if any(_frictional(summary) for summary in summaries.values()):
        friction = (
            " Frictional sweeps add z and the sliding fraction, from their first "
            "frictional point (docs/quantities.md#friction)."
        )
    lines = [
        "# What the statistics depend on: the significant shifts of every sweep",
        "",
        "Per sweep and region, each point against the sweep's first point: the shifts of "
        "rho_nc, mean n_c, <w^2> and P(w→0) that stay significant after the Holm "
        "correction over that sweep's summary (permutation tests over packings, "
        "docs/quantities.md#significance); `packings`: the fewest of any point." + friction,
        "",
        markdown_table(header, rows, ["l", "l", "r", "l", "l"]),
    ]
    return "\n".join(lines)


def _cell_axis(value: np.ndarray) -> str:
    v = value.item() if hasattr(value, "item") else value
    return f"{v:g}" if isinstance(v, float) else str(v)


def _int(value: np.ndarray) -> str:
    v = float(value)
    return str(int(v)) if np.isfinite(v) else "–"


__all__ = ["SHOWN_REGIONS", "SMALL_COUNT", "study_table", "summary_table"]
