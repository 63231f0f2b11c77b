"""Shifts between scenarios, tested over packings: docs/quantities.md#significance.

A :class:`Layout` fixes the regions, contact sets, n_c classes and rescaling slices
of a comparison; :meth:`Layout.pack` turns one ``stats.nc`` into per-realization
features (R, F) -- the counts per n_c class, the sums of W^p per rescaling slice,
the counts below w0 per region and the sums of |F|^p per contact set -- and
:meth:`Layout.statistic` maps summed features of any group of packings to every
compared quantity at once:

==========  =================  ==============================================
quantity    shape              meaning
==========  =================  ==============================================
rho_nc      (region, n_c)      fraction with that n_c
mean_nc     (region,)          mean n_c
w2_sliced   (region,)          <w^2>, w rescaled within height slices
w2          (region,)          <w^2>, w rescaled over the whole region
p_w_low     (region,)          P(w -> 0): density of w on [0, w0)
f2, f3      (force_set,)       <f^2>, <f^3>
==========  =================  ==============================================

and, where a layout is frictional (some of its Datasets have the frictional
per-realization counts of :mod:`granstudy.analysis.friction_stats`), after those:

====================  =========  ===========================================
coordination_number   (region,)  mean z of the non-rattlers
sliding_fraction      (region,)  fraction of the region's contacts sliding
====================  =========  ===========================================

(NaN for a frictionless Dataset in a frictional layout).  A frictionless layout
has exactly the features and quantities it always had.

:func:`compare` tests every quantity of one scenario against a reference with one
set of permutations (:func:`granstudy.analysis.significance.permutation_test`,
paired by seed where the two share seeds); :func:`influence` is the jackknife
over one scenario's packings.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from . import significance as sig
from .errors import AnalysisError

#: The per-realization variables of stats.nc the shifts need.
NEEDED = (
    "nc_count_realization",
    "weight_sums_realization",
    "low_weight_count_realization",
    "force_sums_realization",
    "seed",
)
#: Quantities per region, then per contact set, in the order of the statistic.
REGION_QUANTITIES = ("rho_nc", "mean_nc", "w2_sliced", "w2", "p_w_low")
SET_QUANTITIES = ("f2", "f3")
#: Frictional layouts: the quantities per region after those.
FRICTION_QUANTITIES = ("coordination_number", "sliding_fraction")
#: The per-realization counts (region, realization) of a frictional stats.nc they need.
FRICTION_NEEDED = (
    "rattler_count_realization",
    "contact_number_sum_realization",
    "region_contact_count_realization",
    "sliding_count_realization",
)
#: Powers of the per-realization sums used (index into the ``power`` dimension).
N_POWERS = 4


def low_weight(ds: xr.Dataset) -> float:
    """The threshold w0 a statistics Dataset was made with (its ``analysis_params``)."""
    return float(json.loads(ds.attrs.get("analysis_params", "{}")).get("low_weight", 0.1))


@dataclass(frozen=True)
class Layout:
    """The regions, contact sets, n_c classes and rescaling slices compared.

    Attributes
    ----------
    regions, sets : tuple of str
    n_c : int
        Classes 0 .. n_c - 1.
    slices : int
        Rescaling slices (the ``weight_slice`` dimension, padded).
    w0 : float
        Threshold of P(w -> 0).
    friction : bool
        Some Dataset has the frictional counts: the layout has :data:`FRICTION_QUANTITIES`.
    """

    regions: tuple[str, ...]
    sets: tuple[str, ...]
    n_c: int
    slices: int
    w0: float
    friction: bool = False

    @classmethod
    def of(cls, stats: Sequence[xr.Dataset], regions: Sequence[str], sets: Sequence[str]) -> Layout:
        """The layout that holds every Dataset of ``stats``."""
        for ds in stats:
            missing = [v for v in NEEDED if v not in ds.variables]
            if missing:
                raise AnalysisError(
                    f"statistics of {ds.attrs.get('scenario', '?')!r} lack {', '.join(missing)}: "
                    "made by an older granstudy; rerun the analyse rule"
                )
        w0 = {low_weight(ds) for ds in stats}
        if len(w0) > 1:
            raise AnalysisError(f"statistics made with different low_weight {sorted(w0)}")
        return cls(
            tuple(regions),
            tuple(sets),
            max(ds.sizes["n_c"] for ds in stats),
            max(ds.sizes["weight_slice"] for ds in stats),
            w0.pop(),
            any(is_frictional_stats(ds) for ds in stats),
        )

    @property
    def _widths(self) -> tuple[int, int, int, int]:
        g, s = len(self.regions), len(self.sets)
        return g * self.n_c, g * self.slices * N_POWERS, g, s * N_POWERS

    def _friction_features(self, ds: xr.Dataset, nc: np.ndarray) -> np.ndarray:
        """(R, 4 G): per region the non-rattlers, their sum of z, the contacts, the sliding."""
        r, g = ds.sizes["realization"], len(self.regions)
        out = np.zeros((r, 4, g))
        if not is_frictional_stats(ds):
            return out.reshape(r, -1)  # zeros: every frictional quantity NaN
        have = [str(v) for v in ds["region"].values]
        for i, region in enumerate(self.regions):
            if region not in have:
                continue
            one = ds.sel(region=region)
            out[:, 0, i] = nc[:, i].sum(axis=-1) - one["rattler_count_realization"].values
            for j, name in enumerate(FRICTION_NEEDED[1:], start=1):
                out[:, j, i] = one[name].values
        return out.reshape(r, -1)

    def pack(self, ds: xr.Dataset) -> np.ndarray:
        """float64 (R, F): the per-realization features of one statistics Dataset."""
        r = ds.sizes["realization"]
        g, s = len(self.regions), len(self.sets)
        nc = np.zeros((r, g, self.n_c))
        sums = np.zeros((r, g, self.slices, N_POWERS))
        low = np.zeros((r, g))
        force = np.zeros((r, s, N_POWERS))
        have = [str(v) for v in ds["region"].values]
        for i, region in enumerate(self.regions):
            if region not in have:
                continue
            one = ds.sel(region=region)
            k, j = ds.sizes["n_c"], ds.sizes["weight_slice"]
            nc[:, i, :k] = one["nc_count_realization"].transpose("realization", "n_c").values
            w = one["weight_sums_realization"].transpose("realization", "weight_slice", "power")
            sums[:, i, :j] = w.values[..., :N_POWERS]
            low[:, i] = one["low_weight_count_realization"].values
        have_sets = [str(v) for v in ds["force_set"].values]
        for i, name in enumerate(self.sets):
            if name in have_sets:
                f = ds["force_sums_realization"].sel(force_set=name)
                force[:, i] = f.transpose("realization", "power").values[:, :N_POWERS]
        parts = [nc.reshape(r, -1), sums.reshape(r, -1), low, force.reshape(r, -1)]
        if self.friction:
            parts.append(self._friction_features(ds, nc))
        return np.concatenate(parts, axis=1)

    def statistic(self, x: np.ndarray) -> np.ndarray:
        """(M, F) summed features -> (M, Q) every quantity (see :meth:`unpack`)."""
        m, g, s = x.shape[0], len(self.regions), len(self.sets)
        a, b, c, d = np.cumsum(self._widths)
        nc = x[:, :a].reshape(m, g, self.n_c)
        sums = x[:, a:b].reshape(m, g, self.slices, N_POWERS)
        low = x[:, b:c]
        force = x[:, c:d].reshape(m, s, N_POWERS)
        count = nc.sum(axis=-1)
        p_low = np.full(low.shape, np.nan)
        np.divide(low, count * self.w0, out=p_low, where=count > 0)
        f2 = sig.slab_moment(force[:, :, None, :], 2)
        f3 = sig.slab_moment(force[:, :, None, :], 3)
        parts = [
            sig.fractions(nc).reshape(m, -1),
            sig.mean_label(nc),
            sig.sliced_moment(sums[..., :3]),
            sig.slab_moment(sums, 2),
            p_low,
            f2,
            f3,
        ]
        if self.friction:
            held, z_sum, contacts, sliding = x[:, d:].reshape(m, 4, g).transpose(1, 0, 2)
            parts += [_ratio(z_sum, held), _ratio(sliding, contacts)]
        return np.concatenate(parts, axis=1)

    def unpack(self, values: np.ndarray) -> dict[str, np.ndarray]:
        """(..., Q) -> quantity name -> (..., region, n_c), (..., region) or (..., force_set)."""
        values = np.asarray(values)
        lead, g, k = values.shape[:-1], len(self.regions), self.n_c
        out = {"rho_nc": values[..., : g * k].reshape(lead + (g, k))}
        at = g * k
        for name in REGION_QUANTITIES[1:]:
            out[name], at = values[..., at : at + g], at + g
        for name in SET_QUANTITIES:
            out[name], at = values[..., at : at + len(self.sets)], at + len(self.sets)
        if self.friction:
            for name in FRICTION_QUANTITIES:
                out[name], at = values[..., at : at + g], at + g
        return out


def is_frictional_stats(ds: xr.Dataset) -> bool:
    """Whether a statistics Dataset has the frictional per-realization counts.

    Raises
    ------
    AnalysisError
        If it has frictional statistics without them (an older granstudy made it).
    """
    if "coordination_number" not in ds.variables:
        return False
    missing = [v for v in FRICTION_NEEDED if v not in ds.variables]
    if missing:
        raise AnalysisError(
            f"frictional statistics of {ds.attrs.get('scenario', '?')!r} lack "
            f"{', '.join(missing)}: made by an older granstudy; rerun the analyse rule"
        )
    return True


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    out = np.full(np.shape(num), np.nan)
    np.divide(num, den, out=out, where=den > 0)
    return out


def compare(
    layout: Layout,
    other: xr.Dataset,
    reference: xr.Dataset,
    n_perm: int,
    rng: np.random.Generator,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], int]:
    """Every quantity of ``other`` minus the ``reference``'s, with permutation p-values.

    Returns
    -------
    shift, p_value : dict of quantity name -> array (see :meth:`Layout.unpack`)
        p is NaN where the shift is undefined, and for a class without a particle
        in either scenario (no test).
    paired : int
        Packings paired by seed.
    """
    a, b = layout.pack(other), layout.pack(reference)
    pairs = sig.seed_pairs(other["seed"].values, reference["seed"].values)
    pairs = [p for p in pairs if int(other["seed"].values[p[0]]) >= 0]
    result = sig.permutation_test(layout.statistic, a, b, n_perm, rng, pairs)
    shift, p = layout.unpack(result.difference), layout.unpack(result.p_value)
    g, k = len(layout.regions), layout.n_c
    both = (a[:, : g * k].sum(axis=0) + b[:, : g * k].sum(axis=0)).reshape(g, k)
    p["rho_nc"] = np.where(both > 0, p["rho_nc"], np.nan)
    return shift, p, result.paired


def influence(
    layout: Layout, ds: xr.Dataset
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The jackknife over one scenario's packings: the largest move and whose it is.

    Returns
    -------
    largest, seed : dict of quantity name -> array
        max over packings i of |value without packing i - value|, and the seed of
        that packing (-1 where undefined).
    """
    x = layout.pack(ds)
    moves = sig.jackknife_influence(layout.statistic, x)  # (R, Q)
    ok = np.isfinite(moves)
    filled = np.where(ok, moves, -np.inf)
    which = np.argmax(filled, axis=0)
    largest = np.where(ok.any(axis=0), filled.max(axis=0), np.nan)
    seeds = np.asarray(ds["seed"].values, dtype=np.int64)[which]
    seeds = np.where(ok.any(axis=0), seeds, -1)
    return layout.unpack(largest), layout.unpack(seeds)


__all__ = [
    "FRICTION_NEEDED",
    "FRICTION_QUANTITIES",
    "NEEDED",
    "REGION_QUANTITIES",
    "SET_QUANTITIES",
    "Layout",
    "compare",
    "influence",
    "is_frictional_stats",
]
