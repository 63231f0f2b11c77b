"""A parameter study's summary: the key observables of every point against the sweep's axes.

:func:`sweep_summary` maps the statistics of a sweep's points
(:func:`granstudy.analysis.stats.compute_stats`, one Dataset per point) to one
Dataset whose dimensions are the sweep's axes (a grid: one dimension per axis; a
zip: the first axis, the others as coordinates along it) followed by ``region``,
``n_c`` or ``force_set``:

==============================  ===================  =============================================
variable                        dims (after axes)    meaning
==============================  ===================  =============================================
point                           ()                   the point's scenario name
n_realizations                  ()                   realizations (packings) of the point
error_uncertainty               ()                   relative uncertainty of an error
                                                     from R packings, 1/sqrt(2(R-1))
region_count, region_packings   (region)             particles in the region; packings with any
nc_count, nc_packings           (region, n_c)        particles with that n_c; packings with any
rho_nc, _error, _lower, _upper  (region, n_c)        fraction with that n_c, error, 68 % interval
mean_nc, mean_nc_error          (region)             mean n_c
w2_sliced, w2_sliced_error      (region)             <w^2>, w rescaled within height slices
w2, w2_error                    (region)             <w^2>, w rescaled over the whole region
low_weight_count                (region)             particles with w < w0
p_w_low, _error, _lower, _upper (region)             P(w -> 0): density of w on [0, w0)
force_count, force_packings     (force_set)          contacts in the set; packings with any
f2, f2_error                    (force_set)          <f^2>
{q}_shift, {q}_p_value          as q                 q minus the first point's; permutation p
{q}_p_adjusted, {q}_sigma       as q                 Holm-corrected p; its two-sided normal z
{q}_influence, _influence_seed  as q                 largest jackknife move / error; whose seed
==============================  ===================  =============================================

for q in rho_nc, mean_nc, w2_sliced, p_w_low, f2 (:data:`TESTED`).  Where some point is
frictional (its ``stats.nc`` has the frictional statistics of
:mod:`granstudy.analysis.friction_stats`), the summary adds, per region,

==============================  ===================  =============================================
coordination_number, _error     (region)             mean coordination number z (no rattlers)
rattler_fraction, _error        (region)             fraction of the particles that are rattlers
region_contact_count            (region)             contacts of the region
sliding_count                   (region)             of them at the Coulomb limit
sliding_fraction, _error        (region)             their fraction; error NaN at a count 0 or all
==============================  ===================  =============================================

and tests coordination_number and sliding_fraction (:data:`FRICTION_TESTED`) like the
others, but from the first frictional point (attribute ``friction_reference_point``):
a frictionless point (mu = 0) has no such values, so they are NaN there.  A summary
of frictionless points only is as it always was.  The regions and
n_c are the union over the points; a region a point lacks, or has no particle in,
is NaN everywhere; a class beyond a non-empty region's largest n_c has rho_nc = 0
with a NaN error (a bootstrap of a zero count cannot resolve it) and a nonzero
interval.  The shifts, tests and intervals are those of docs/quantities.md#significance.
:func:`summary_table` renders the bottom regions and the bulk as Markdown.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr

from .. import version
from ..metadata import annotate, register
from ..sweeps import Sweep, coordinate
from . import shifts
from . import significance as sig
from .errors import AnalysisError
from .params import AnalysisParams
from .summary_table import summary_table

#: The summary's plain variables: their dimensions after the sweep's axes.
VAR_DIMS = {
    "n_realizations": (),
    "error_uncertainty": (),
    "region_count": ("region",),
    "region_packings": ("region",),
    "nc_count": ("region", "n_c"),
    "nc_packings": ("region", "n_c"),
    "rho_nc": ("region", "n_c"),
    "rho_nc_error": ("region", "n_c"),
    "rho_nc_lower": ("region", "n_c"),
    "rho_nc_upper": ("region", "n_c"),
    "mean_nc": ("region",),
    "mean_nc_error": ("region",),
    "w2_sliced": ("region",),
    "w2_sliced_error": ("region",),
    "w2": ("region",),
    "w2_error": ("region",),
    "low_weight_count": ("region",),
    "p_w_low": ("region",),
    "p_w_low_error": ("region",),
    "p_w_low_lower": ("region",),
    "p_w_low_upper": ("region",),
    "force_count": ("force_set",),
    "force_packings": ("force_set",),
    "f2": ("force_set",),
    "f2_error": ("force_set",),
}
#: The tested quantities: label and dimensions after the axes.
TESTED = {
    "rho_nc": ("rho_nc", ("region", "n_c")),
    "mean_nc": ("mean n_c", ("region",)),
    "w2_sliced": ("<w^2> (sliced)", ("region",)),
    "p_w_low": ("P(w -> 0)", ("region",)),
    "f2": ("<f^2>", ("force_set",)),
}
#: Frictional summaries: the plain variables added, dimensions after the axes.
FRICTION_VAR_DIMS = {
    "coordination_number": ("region",),
    "coordination_number_error": ("region",),
    "rattler_fraction": ("region",),
    "rattler_fraction_error": ("region",),
    "region_contact_count": ("region",),
    "sliding_count": ("region",),
    "sliding_fraction": ("region",),
    "sliding_fraction_error": ("region",),
}
#: Frictional summaries: the tested quantities added (shifts from the first frictional point).
FRICTION_TESTED = {
    "coordination_number": ("z", ("region",)),
    "sliding_fraction": ("sliding fraction", ("region",)),
}
#: Suffix of each test variable -> long name (q: the quantity's label).
TEST_VARIABLES = {
    "shift": "{q} minus the first point's",
    "p_value": "two-sided permutation p-value over packings of the shift of {q}",
    "p_adjusted": "Holm-corrected p-value of the shift of {q} (family: the whole summary)",
    "sigma": "two-sided normal equivalent z of the corrected p-value of {q}",
    "influence": "largest move of {q} by leaving out one packing, in units of its error",
    "influence_seed": "seed of the packing whose removal moves {q} most (-1: none)",
}
for _name, (_label, _) in (TESTED | FRICTION_TESTED).items():
    for _suffix, _long in TEST_VARIABLES.items():
        register(f"{_name}_{_suffix}", "1", _long.format(q=_label))
#: Variables read from each point's stats.nc.
NEEDED = (
    tuple(
        v
        for v in VAR_DIMS
        if v not in {"n_realizations", "error_uncertainty"} and not v.endswith(("_lower", "_upper"))
        if not v.endswith("_packings")
    )
    + shifts.NEEDED
)


def _dims(sweep: Sweep) -> tuple[list[str], dict[str, tuple[list[str], list]]]:
    """(dimension names, coordinates) of the sweep's axes."""
    if sweep.mode == "zip":
        dim = sweep.axes[0].name
        return [dim], {a.name: ([dim], coordinate(a)) for a in sweep.axes}
    return [a.name for a in sweep.axes], {a.name: ([a.name], coordinate(a)) for a in sweep.axes}


def _check(sweep: Sweep, stats_by_point: Mapping[str, xr.Dataset]) -> None:
    missing = [p.name for p in sweep.points() if p.name not in stats_by_point]
    if missing:
        raise AnalysisError(f"sweep {sweep.name!r}: no statistics for {', '.join(missing)}")
    for name, ds in stats_by_point.items():
        absent = [v for v in NEEDED if v not in ds.variables]
        if absent:
            raise AnalysisError(
                f"sweep {sweep.name!r}, point {name}: not a statistics Dataset of this "
                f"granstudy (missing {', '.join(absent)}; rerun the analyse rule)"
            )


def _no_spread(count: Any, total: Any) -> Any:
    """Where a count is 0 or all: every bootstrap resample gives the same fraction."""
    return (count == 0) | (count == total)


def _fill_point(out: dict[str, np.ndarray], at: tuple, ds: xr.Dataset, layout) -> None:
    """The values, errors and counts of one point (regions and sets in ``layout``'s order)."""
    r = int(ds.attrs.get("n_realizations", ds.sizes["realization"]))
    out["n_realizations"][at] = r
    out["error_uncertainty"][at] = 1.0 / np.sqrt(2.0 * (r - 1)) if r > 1 else np.nan
    for region in ds["region"].values:
        i = layout.regions.index(str(region))
        one = ds.sel(region=region)
        total = int(one["region_count"])
        if total == 0:  # an empty region: NaN everywhere
            continue
        k = one.sizes["n_c"]
        per_real = one["nc_count_realization"].transpose("realization", "n_c").values
        cells = at + (i,)
        out["region_count"][cells] = total
        out["region_packings"][cells] = int((per_real.sum(axis=1) > 0).sum())
        out["nc_count"][cells] = 0.0
        out["nc_count"][cells + (slice(0, k),)] = one["nc_count"].values
        out["nc_packings"][cells] = 0.0
        out["nc_packings"][cells + (slice(0, k),)] = (per_real > 0).sum(axis=0)
        out["rho_nc"][cells] = 0.0  # no particle of that n_c: a fraction 0
        out["rho_nc"][cells + (slice(0, k),)] = one["rho_nc"].values
        out["rho_nc_error"][cells + (slice(0, k),)] = one["rho_nc_error"].values
        flat = _no_spread(out["nc_count"][cells], total)
        out["rho_nc_error"][cells] = np.where(flat, np.nan, out["rho_nc_error"][cells])
        for name in ("mean_nc", "w2", "w2_sliced", "p_w_low", "low_weight_count"):
            out[name][cells] = float(one[name])
        for name in ("mean_nc_error", "w2_error", "w2_sliced_error", "p_w_low_error"):
            out[name][cells] = float(one[name])
        if _no_spread(int(one["low_weight_count"]), total):
            out["p_w_low_error"][cells] = np.nan
    for force_set in ds["force_set"].values:
        i = layout.sets.index(str(force_set))
        one = ds.sel(force_set=force_set)
        for name in ("force_count", "f2", "f2_error"):
            out[name][at + (i,)] = float(one[name])
        n = one["force_sums_realization"].isel(power=0).values
        out["force_packings"][at + (i,)] = int((n > 0).sum())


def _fill_friction(out: dict[str, np.ndarray], at: tuple, ds: xr.Dataset, layout) -> None:
    """The frictional values of one frictional point (regions in ``layout``'s order)."""
    for region in ds["region"].values:
        one = ds.sel(region=region)
        if int(one["region_count"]) == 0:
            continue
        cells = at + (layout.regions.index(str(region)),)
        for name in FRICTION_VAR_DIMS:
            out[name][cells] = float(one[name])
        if _no_spread(int(one["sliding_count"]), int(one["region_contact_count"])):
            out["sliding_fraction_error"][cells] = np.nan


def _fallback_deff(deff: np.ndarray) -> np.ndarray:
    """Per region: the largest known design effect of its classes, else 1."""
    known = np.where(np.isfinite(deff), deff, -np.inf).max(axis=-1)
    return np.where(np.isfinite(known), known, 1.0)


def _intervals(out: dict[str, np.ndarray], w0: float) -> None:
    """68 % Wilson intervals of rho_nc and P(w -> 0), widened by the design effect."""
    total = out["region_count"]
    deff = sig.design_effect(out["rho_nc"], out["rho_nc_error"], total[..., None])
    fallback = _fallback_deff(deff)
    deff = np.where(np.isfinite(deff), deff, fallback[..., None])
    out["rho_nc_lower"], out["rho_nc_upper"] = sig.wilson_interval(
        out["nc_count"], total[..., None], deff
    )
    low = out["low_weight_count"]
    frac = np.full(low.shape, np.nan)
    np.divide(low, total, out=frac, where=total > 0)
    d_low = sig.design_effect(frac, out["p_w_low_error"] * w0, total)
    d_low = np.where(np.isfinite(d_low), d_low, fallback)
    lower, upper = sig.wilson_interval(low, total, d_low)
    out["p_w_low_lower"], out["p_w_low_upper"] = lower / w0, upper / w0


def _family_size(out: dict[str, np.ndarray], places: list[tuple], refs: dict[str, int]) -> int:
    """The tests of the summary: every quantity defined at a point and at its reference
    point (a class of n_c only where one of the two has a particle of it)."""
    m = 0
    for q, r in refs.items():
        ref = places[r]
        for at in places[r + 1 :]:
            defined = np.isfinite(out[q][at]) & np.isfinite(out[q][ref])
            if q == "rho_nc":
                defined &= (out["nc_count"][at] + out["nc_count"][ref]) > 0
            m += int(defined.sum())
    return m


def _references(stats: list[xr.Dataset], frictional: bool) -> dict[str, int]:
    """The point each tested quantity's shifts are from: the first, or for the frictional
    quantities the first frictional point."""
    refs = dict.fromkeys(TESTED, 0)
    if frictional:
        first = next(i for i, ds in enumerate(stats) if shifts.is_frictional_stats(ds))
        refs |= dict.fromkeys(FRICTION_TESTED, first)
    return refs


def _influences(out: dict[str, np.ndarray], at: tuple, ds: xr.Dataset, layout, tested) -> None:
    """The jackknife of one point: each value's largest move in units of its error."""
    largest, seed = shifts.influence(layout, ds)
    for q in tested:
        err = out[f"{q}_error"][at]
        ratio = np.full(err.shape, np.nan)
        np.divide(largest[q], err, out=ratio, where=np.isfinite(err) & (err > 0))
        out[f"{q}_influence"][at] = np.where(np.isfinite(out[q][at]), ratio, np.nan)
        out[f"{q}_influence_seed"][at] = np.where(np.isfinite(ratio), seed[q], -1)


def _tests(
    out: dict[str, np.ndarray],
    places: list[tuple],
    stats: list[xr.Dataset],
    layout: shifts.Layout,
    params: AnalysisParams,
    refs: dict[str, int],
) -> int:
    """Shifts from each quantity's reference point (:func:`_references`), permutation
    p-values, Holm over the family, jackknife.

    Returns the resamples of each test (:func:`granstudy.analysis.significance.resamples_for`).
    """
    for q in refs:
        for suffix in ("shift", "p_value", "influence"):
            out[f"{q}_{suffix}"] = np.full(out[q].shape, np.nan)
        out[f"{q}_influence_seed"] = np.full(out[q].shape, -1.0)
    n_perm = sig.resamples_for(
        _family_size(out, places, refs), params.significance_level, params.permutations
    )
    for i, (at, ds) in enumerate(zip(places, stats)):
        _influences(out, at, ds, layout, refs)
        for r in sorted(set(refs.values())):
            mine = [q for q, ref in refs.items() if ref == r]
            if i == r:
                for q in mine:
                    out[f"{q}_shift"][at] = np.where(np.isfinite(out[q][at]), 0.0, np.nan)
            if i <= r:
                continue
            key = (i,) if r == 0 else (i, r)  # the first point's tests: the seeds they had
            rng = np.random.default_rng(
                np.random.SeedSequence(params.bootstrap_seed, spawn_key=key)
            )
            shift, p, _ = shifts.compare(layout, ds, stats[r], n_perm, rng)
            for q in mine:
                defined = np.isfinite(out[q][at]) & np.isfinite(out[q][places[r]])
                out[f"{q}_shift"][at] = np.where(defined, shift[q], np.nan)
                out[f"{q}_p_value"][at] = np.where(defined, p[q], np.nan)
    family = np.concatenate([out[f"{q}_p_value"].ravel() for q in refs])
    adjusted = sig.holm(family)
    start = 0
    for q in refs:
        size = out[f"{q}_p_value"].size
        out[f"{q}_p_adjusted"] = adjusted[start : start + size].reshape(out[q].shape)
        out[f"{q}_sigma"] = sig.sigma_equivalent(out[f"{q}_p_adjusted"])
        start += size
    return n_perm


def sweep_summary(
    sweep: Sweep, stats_by_point: Mapping[str, xr.Dataset], params: AnalysisParams | None = None
) -> xr.Dataset:
    """The summary Dataset of ``sweep`` (see the module doc).

    Parameters
    ----------
    sweep : Sweep
    stats_by_point : mapping of point name -> statistics Dataset
        Every point of the sweep.
    params : AnalysisParams, optional
        ``permutations``, ``significance_level`` and ``bootstrap_seed`` (the tests'
        seed) are used; defaults: ``AnalysisParams()``.
    """
    params = AnalysisParams() if params is None else params
    _check(sweep, stats_by_point)
    points = sweep.points()
    stats = [stats_by_point[p.name] for p in points]
    regions = list(dict.fromkeys(str(r) for ds in stats for r in ds["region"].values))
    sets = list(dict.fromkeys(str(s) for ds in stats for s in ds["force_set"].values))
    layout = shifts.Layout.of(stats, regions, sets)
    dims, coords = _dims(sweep)
    shape = [len(coords[d][1]) for d in dims]
    sizes = {"region": len(regions), "n_c": layout.n_c, "force_set": len(sets)}
    var_dims = VAR_DIMS | (FRICTION_VAR_DIMS if layout.friction else {})
    out = {n: np.full(shape + [sizes[d] for d in e], np.nan) for n, e in var_dims.items()}
    names = np.empty(shape, dtype=object)
    places: list[tuple] = []
    for point, ds in zip(points, stats):
        at: tuple[Any, ...] = point.index[:1] if sweep.mode == "zip" else point.index
        names[at] = point.name
        places.append(at)
        _fill_point(out, at, ds, layout)
        if layout.friction and shifts.is_frictional_stats(ds):
            _fill_friction(out, at, ds, layout)
    _intervals(out, layout.w0)
    refs = _references(stats, layout.friction)
    n_perm = _tests(out, places, stats, layout, params, refs)
    tested = TESTED | (FRICTION_TESTED if layout.friction else {})
    for q, (_, extra) in tested.items():
        var_dims |= {f"{q}_{s}": extra for s in TEST_VARIABLES}
    data = {name: (dims + list(var_dims[name]), values) for name, values in out.items()}
    data["point"] = (dims, names.astype(str))
    ds = annotate(
        xr.Dataset(
            data,
            coords={
                "region": ("region", np.array(regions, dtype=str)),
                "n_c": ("n_c", np.arange(layout.n_c, dtype=np.int32)),
                "force_set": ("force_set", np.array(sets, dtype=str)),
            },
        )
    )
    # the axes' coordinates are named after the swept fields, so they are not in the registry
    ds = ds.assign_coords(
        {
            name: xr.Variable(
                d,
                values,
                {"long_name": f"swept scenario field {axis.path}", "units": _axis_units(axis.path)},
            )
            for axis, (name, (d, values)) in zip(sweep.axes, coords.items())
        }
    )
    ds.attrs = {
        "title": f"granstudy parameter study {sweep.name}: observables against "
        f"{', '.join(a.path for a in sweep.axes)}",
        "Conventions": "CF-1.10",
        "sweep": sweep.name,
        "base": sweep.base,
        "mode": sweep.mode,
        "axes": " ".join(a.path for a in sweep.axes),
        "reference_point": points[0].name,
        "test": "permutation test over packings, two-sided, paired by seed where shared",
        "permutations": int(n_perm),
        "correction": "holm",
        "significance_level": float(params.significance_level),
        "tests_in_family": int(sum(np.isfinite(out[f"{q}_p_value"]).sum() for q in refs)),
        "low_weight": float(layout.w0),
        "weight_slice": float(_weight_slice(stats[0])),
        "granstudy_version": version(),
    }
    if layout.friction:
        ds.attrs["friction_reference_point"] = points[refs["coordination_number"]].name
    return ds


def _weight_slice(ds: xr.Dataset) -> float:
    return float(json.loads(ds.attrs.get("analysis_params", "{}")).get("weight_slice", 1.0))


#: Units of the fields a sweep may set (the rest are dimensionless or labels).
_UNITS = {
    "width": "d",
    "radius.min": "d",
    "radius.max": "d",
    "damping": "sqrt(g/d)",
    "bottom.arc_radius": "d",
    "protocol.gas_speed": "sqrt(g d)",
    "protocol.settle_min_time": "sqrt(d/g)",
    "protocol.settle_max_time": "sqrt(d/g)",
    "protocol.max_time": "sqrt(d/g)",
    "protocol.dt_max": "sqrt(d/g)",
    "protocol.time_step": "sqrt(d/g)",
    "protocol.skin": "d",
    "protocol.settle_kinetic_energy": "m0 g d",
}


def _axis_units(path: str) -> str:
    return _UNITS.get(path, "1")


__all__ = ["FRICTION_TESTED", "TESTED", "summary_table", "sweep_summary"]
