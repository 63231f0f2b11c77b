"""Tables across scenarios, from their statistics (:func:`granstudy.analysis.stats.compute_stats`).

- :func:`rho_nc_table`: rho_nc per scenario and region, as Markdown;
- :func:`protocol_comparison`: rho_nc (bulk, bottom layer), <w^2> (bulk, bottom
  layer), <f^2> and <f^3> (bulk) across scenarios, with the difference to a
  reference scenario in units of the combined error, as a Dataset;
  :func:`comparison_table` renders it as Markdown.

Numbers are written with two significant digits of their error (three decimals
where the error is unknown), so that a table never claims more than it knows.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import xarray as xr

from ..metadata import annotate
from . import shifts
from . import significance as sig
from .errors import AnalysisError
from .params import AnalysisParams

#: Errors below this (relative to max(1, |value|)) are rounding noise: shown as 0.
ROUNDING = 1e-9
#: Regions whose rho_nc the protocol comparison shows.
COMPARED_REGIONS = ("bulk", "bottom_layer")
#: Frictional scenarios: the quantities the protocol comparison adds, by their labels.
FRICTION_LABELS = {"coordination_number": "z", "sliding_fraction": "sliding fraction"}


def format_value(value: float, error: float) -> str:
    """``value ± error`` rounded to two significant digits of the error."""
    if not np.isfinite(value):
        return "–"
    if not np.isfinite(error):
        return f"{value:.3f}"
    if error <= ROUNDING * max(1.0, abs(value)):  # no spread, up to rounding
        return "0" if value == 0 else f"{value:.3f} ± 0"
    decimals = min(8, max(0, 1 - math.floor(math.log10(error))))
    return f"{value:.{decimals}f} ± {error:.{decimals}f}"


def markdown_table(header: list[str], rows: list[list[str]], align: list[str]) -> str:
    """A Markdown table: a header row, an alignment row (``"l"`` left, else right), the rows."""
    lines = [
        "| " + " | ".join(header) + " |",
        "|" + "|".join(":---" if a == "l" else "---:" for a in align) + "|",
    ]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _check(stats_by_scenario: Mapping[str, xr.Dataset]) -> None:
    if not stats_by_scenario:
        raise AnalysisError("no scenarios to tabulate")
    for name, ds in stats_by_scenario.items():
        missing = [v for v in ("rho_nc", "rho_nc_error", "region_count") if v not in ds.variables]
        if missing:
            raise AnalysisError(
                f"scenario {name!r}: not a statistics Dataset (missing {', '.join(missing)})"
            )


def rho_nc_table(stats_by_scenario: Mapping[str, xr.Dataset]) -> str:
    """Markdown table of rho_nc (with bootstrap errors) per scenario and region.

    Parameters
    ----------
    stats_by_scenario : mapping of scenario name -> statistics Dataset
        In the order the rows should appear.

    Returns
    -------
    str
        One row per (scenario, region), one column per n_c (the union over scenarios),
        plus the realizations and particles that went into each row.
    """
    _check(stats_by_scenario)
    n_cs = sorted({int(k) for ds in stats_by_scenario.values() for k in ds["n_c"].values})
    header = ["scenario", "region", "realizations", "particles"] + [f"n_c = {k}" for k in n_cs]
    rows = []
    for name, ds in stats_by_scenario.items():
        for region in ds["region"].values:
            one = ds.sel(region=region)
            cells = []
            for k in n_cs:
                if k in ds["n_c"].values:
                    cells.append(
                        format_value(
                            float(one["rho_nc"].sel(n_c=k)), float(one["rho_nc_error"].sel(n_c=k))
                        )
                    )
                else:
                    cells.append("0")
            rows.append(
                [
                    name,
                    str(region),
                    str(ds.attrs.get("n_realizations", "?")),
                    str(int(one["region_count"])),
                ]
                + cells
            )
    return markdown_table(header, rows, ["l", "l", "r", "r"] + ["r"] * len(n_cs))


def _compared(
    ds: xr.Dataset, n_cs: list[int], friction: bool = False
) -> dict[str, tuple[float, float]]:
    """Quantity label -> (value, error) for one scenario (NaN where it has no such entry).

    ``friction``: some scenario of the table is frictional; then z and the sliding
    fraction of the compared regions follow the others (NaN for a frictionless one).
    """
    nan = (math.nan, math.nan)
    regions = list(ds["region"].values)
    found: dict[str, tuple[float, float]] = {}
    for region in COMPARED_REGIONS:
        for k in n_cs:
            if region in regions and k in ds["n_c"].values:
                one = ds.sel(region=region, n_c=k)
                found[f"rho_{k} ({region})"] = (float(one["rho_nc"]), float(one["rho_nc_error"]))
            elif region in regions:
                found[f"rho_{k} ({region})"] = (0.0, 0.0)
            else:
                found[f"rho_{k} ({region})"] = nan
    for region in COMPARED_REGIONS:
        found[f"<w^2> ({region})"] = (
            (float(ds["w2"].sel(region=region)), float(ds["w2_error"].sel(region=region)))
            if region in regions
            else nan
        )
    sets = list(ds["force_set"].values) if "force_set" in ds.coords else []
    for moment in ("f2", "f3"):
        label = f"<f^{moment[1]}> (bulk)"
        found[label] = (
            (
                float(ds[moment].sel(force_set="bulk")),
                float(ds[f"{moment}_error"].sel(force_set="bulk")),
            )
            if "bulk" in sets
            else nan
        )
    if friction:
        for name, label in FRICTION_LABELS.items():
            for region in COMPARED_REGIONS:
                found[f"{label} ({region})"] = (
                    (
                        float(ds[name].sel(region=region)),
                        float(ds[f"{name}_error"].sel(region=region)),
                    )
                    if region in regions and name in ds.variables
                    else nan
                )
    return found


def _tested(
    stats_by_scenario: Mapping[str, xr.Dataset],
    reference: str,
    quantities: list[str],
    n_tests: int,
    params: AnalysisParams,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Permutation p-values (scenario, quantity) against the reference, Holm-corrected, the
    packings paired with the reference's and the resamples of each test."""
    names = list(stats_by_scenario)
    stats = list(stats_by_scenario.values())
    regions = list(dict.fromkeys(str(r) for ds in stats for r in ds["region"].values))
    sets = list(dict.fromkeys(str(s) for ds in stats for s in ds["force_set"].values))
    layout = shifts.Layout.of(stats, regions, sets)
    p = np.full((len(names), len(quantities)), np.nan)
    paired = np.zeros(len(names), dtype=np.int64)
    n_perm = sig.resamples_for(n_tests, params.significance_level, params.permutations)
    for i, name in enumerate(names):
        if name == reference:
            continue
        rng = np.random.default_rng(np.random.SeedSequence(params.bootstrap_seed, spawn_key=(i,)))
        _, pv, paired[i] = shifts.compare(
            layout, stats_by_scenario[name], stats_by_scenario[reference], n_perm, rng
        )
        for j, q in enumerate(quantities):
            p[i, j] = _pick(pv, layout, q)
    return p, sig.holm(p), paired, n_perm


def _pick(values: dict[str, np.ndarray], layout: shifts.Layout, quantity: str) -> float:
    """The entry of :meth:`shifts.Layout.unpack`'s output that a table quantity names."""
    label, region = quantity[:-1].split(" (")
    if label.startswith("rho_"):
        k = int(label[4:])
        if region not in layout.regions or k >= layout.n_c:
            return np.nan
        return float(values["rho_nc"][layout.regions.index(region), k])
    friction = {v: k for k, v in FRICTION_LABELS.items()}
    if label in friction:
        return (
            float(values[friction[label]][layout.regions.index(region)])
            if layout.friction and region in layout.regions
            else np.nan
        )
    if label.startswith("<w^2>"):
        return (
            float(values["w2"][layout.regions.index(region)])
            if region in layout.regions
            else np.nan
        )
    name = {"<f^2>": "f2", "<f^3>": "f3"}[label]
    return float(values[name][layout.sets.index(region)]) if region in layout.sets else np.nan


def protocol_comparison(
    stats_by_scenario: Mapping[str, xr.Dataset],
    reference: str,
    params: AnalysisParams | None = None,
) -> xr.Dataset:
    """Compare scenarios (e.g. protocols) against ``reference`` on the study's key numbers.

    Parameters
    ----------
    stats_by_scenario : mapping of scenario name -> statistics Dataset
    reference : str
        The scenario the others are compared with (one of the keys).
    params : AnalysisParams, optional
        ``permutations`` and ``bootstrap_seed`` of the tests, ``significance_level``.

    Returns
    -------
    xarray.Dataset
        On dimensions (``scenario``, ``quantity``): ``comparison_value``,
        ``comparison_error``, ``comparison_difference`` (value minus the reference's),
        ``comparison_p_value`` (two-sided permutation test over packings, paired by
        seed where the two scenarios share seeds: docs/quantities.md#significance),
        ``comparison_p_adjusted`` (Holm over every test of the table) and
        ``comparison_significance`` (the two-sided normal equivalent of the corrected
        p-value, with the sign of the difference); on ``scenario``,
        ``comparison_paired`` (packings paired with the reference's).  The quantities
        are rho_nc for the bulk and the bottom layer (every n_c that some scenario
        has), <w^2> (bulk, bottom layer; w rescaled over the region), <f^2> and <f^3>
        (bulk); where some scenario is frictional, also z and the sliding fraction
        (bulk, bottom layer; docs/quantities.md#friction).
    """
    _check(stats_by_scenario)
    params = AnalysisParams() if params is None else params
    if reference not in stats_by_scenario:
        raise AnalysisError(
            f"reference scenario {reference!r} not among {', '.join(stats_by_scenario)}"
        )
    names = list(stats_by_scenario)
    n_cs = set()
    for ds in stats_by_scenario.values():
        for region in COMPARED_REGIONS:
            if region in ds["region"].values:
                rho = ds["rho_nc"].sel(region=region)
                n_cs |= {int(k) for k, v in zip(ds["n_c"].values, rho.values) if v > 0}
    friction = any(shifts.is_frictional_stats(ds) for ds in stats_by_scenario.values())
    table = {name: _compared(ds, sorted(n_cs), friction) for name, ds in stats_by_scenario.items()}
    quantities = list(table[reference])
    value = np.array([[table[n][q][0] for q in quantities] for n in names])
    error = np.array([[table[n][q][1] for q in quantities] for n in names])
    ref = names.index(reference)
    difference = value - value[ref]
    # a test where both values are defined, and for a fraction where one of them is not 0
    testable = np.isfinite(value) & np.isfinite(value[ref]) & ((value != 0) | (value[ref] != 0))
    testable[ref] = False
    p, adjusted, paired, n_perm = _tested(
        stats_by_scenario, reference, quantities, int(testable.sum()), params
    )
    significance = np.sign(difference) * sig.sigma_equivalent(adjusted)
    ds = xr.Dataset(
        {
            "comparison_value": (("scenario", "quantity"), value),
            "comparison_error": (("scenario", "quantity"), error),
            "comparison_difference": (("scenario", "quantity"), difference),
            "comparison_p_value": (("scenario", "quantity"), p),
            "comparison_p_adjusted": (("scenario", "quantity"), adjusted),
            "comparison_significance": (("scenario", "quantity"), significance),
            "comparison_paired": (("scenario",), paired),
        },
        coords={
            "scenario": np.array(names, dtype=str),
            "quantity": np.array(quantities, dtype=str),
        },
    )
    ds.attrs = {
        "title": "granstudy protocol comparison",
        "reference": reference,
        "n_realizations": [
            int(stats_by_scenario[n].attrs.get("n_realizations", -1)) for n in names
        ],
        "permutations": int(n_perm),
        "correction": "holm",
        "significance_level": float(params.significance_level),
    }
    return annotate(ds)


def comparison_table(comparison: xr.Dataset) -> str:
    """Markdown rendering of :func:`protocol_comparison`: value ± error, and the corrected shift.

    A shift column holds the signed normal equivalent of the Holm-corrected p-value,
    ``*`` where it is significant; a line below the table says how it was tested.
    """
    reference = str(comparison.attrs["reference"])
    level = float(comparison.attrs.get("significance_level", 0.05))
    names = [str(n) for n in comparison["scenario"].values]
    others = [n for n in names if n != reference]
    header = ["quantity", f"{reference} (reference)"]
    for n in others:
        header += [n, f"{n} − ref (σ)"]
    rows = []
    for q in comparison["quantity"].values:
        one = comparison.sel(quantity=q)

        def cell(n: str, one: xr.Dataset = one) -> str:
            s = one.sel(scenario=n)
            return format_value(float(s["comparison_value"]), float(s["comparison_error"]))

        row = [str(q), cell(reference)]
        for n in others:
            z = float(one["comparison_significance"].sel(scenario=n))
            mark = "*" if float(one["comparison_p_adjusted"].sel(scenario=n)) < level else ""
            row += [cell(n), "–" if not np.isfinite(z) else f"{z:+.1f}{mark}"]
        rows.append(row)
    paired = ", ".join(
        f"{n}: {int(comparison['comparison_paired'].sel(scenario=n))}" for n in others
    )
    tests = int(np.isfinite(comparison["comparison_p_value"].values).sum())
    note = (
        "σ: the two-sided normal equivalent of the permutation p-value over packings "
        f"({comparison.attrs.get('permutations', '?')} resamples; packings paired by seed "
        f"with the reference's, {paired}), Holm-corrected over the table's {tests} tests, "
        f"with the sign of the difference; `*`: significant at the family-wise level {level:g}."
    )
    return markdown_table(header, rows, ["l"] + ["r"] * (len(header) - 1)) + "\n" + note + "\n"


__all__ = [
    "comparison_table",
    "format_value",
    "markdown_table",
    "protocol_comparison",
    "rho_nc_table",
]
