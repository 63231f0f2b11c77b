"""The contact quantities of frictional packings (docs/quantities.md#friction).

A frictional packing file (docs/data.md) has, beside what a frictionless one has, per
contact the normal and tangential components ``fn``, ``ft`` of the force on ``a`` by
``b`` (fn n + ft t, n the unit vector from ``b``'s centre, or the bottom's contact
point, to ``a``'s centre, t = (-n_z, n_x)) and the ``sliding`` flag (the contact is at
the Coulomb limit), and the attributes ``friction_mu`` and ``friction_bottom_mu``;
``fx``, ``fz`` stay the total force.  A frictionless file has none of these, and
everything here applies to frictional Datasets only (:func:`is_frictional`).

Definitions (vectorised over a contact list, one packing or merged realizations):

- **Coordination number** z_j: the contacts of particle j with particles that are not
  rattlers, and with the bottom (each bottom contact once: a disk in a cusp has two).
- **Rattler**: a particle with fewer than :data:`RATTLER_CONTACTS` (2) such contacts,
  found recursively: removing a rattler can leave a neighbour with too few contacts,
  which is a rattler too.  A frictional disk has three degrees of freedom and each
  contact blocks two (normal and tangential), so two contacts can hold it (two
  forces along the chord through the contact points); the frictionless criterion,
  d + 1 = 3 contacts, would call such disks rattlers, and frictional packings near
  their isostatic limit z = d + 1 = 3 have many of them.  The bottom is a contact
  partner that is never a rattler.
- **Mobilisation** of a contact: |ft| / (mu fn), mu = ``friction_mu`` for a pair and
  ``friction_bottom_mu`` for a bottom contact; undefined (NaN) where mu = 0 (no
  friction there: ft = 0) or fn = 0.  The Coulomb limit makes it <= 1 up to rounding.
- **Normal direction**: the line of centres, recovered from the force exactly as
  n = F (fn - i ft) / |F|^2 in complex notation (F = (fn + i ft) n): with friction the
  force is not along the line of centres.
- **Contacts of a region** (sliding fraction, mobilisation, P(f_n), P(|f|)): every
  contact with at least one of its particles in the region, each once; a bottom
  contact belongs to the region of its disk.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .errors import AnalysisError

#: Per-contact variables that make a Dataset frictional (all of them, or none).
FRICTION_CONTACT_VARS = ("fn", "ft", "sliding")
#: A particle with fewer contacts than this (with non-rattlers and the bottom) is a rattler.
RATTLER_CONTACTS = 2


def is_frictional(ds: xr.Dataset) -> bool:
    """Whether ``ds`` is a frictional packing (or merged frictional packings).

    Raises
    ------
    AnalysisError
        If it has some of :data:`FRICTION_CONTACT_VARS` but not all.
    """
    have = [v for v in FRICTION_CONTACT_VARS if v in ds.variables]
    if have and len(have) < len(FRICTION_CONTACT_VARS):
        missing = sorted(set(FRICTION_CONTACT_VARS) - set(have))
        raise AnalysisError(
            f"a frictional contact list needs {', '.join(FRICTION_CONTACT_VARS)}; this one "
            f"has {', '.join(have)} but lacks {', '.join(missing)}"
        )
    return bool(have)


def coefficients(ds: xr.Dataset) -> tuple[float, float]:
    """(mu of the pairs, mu of the bottom) from the attributes (bottom: default the pairs')."""
    if "friction_mu" not in ds.attrs:
        raise AnalysisError(
            "a frictional contact list needs the attribute friction_mu (and "
            "friction_bottom_mu), which this Dataset lacks"
        )
    mu = float(ds.attrs["friction_mu"])
    return mu, float(ds.attrs.get("friction_bottom_mu", mu))


def _ab(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    return (np.asarray(ds["a"].values, dtype=np.int64), np.asarray(ds["b"].values, dtype=np.int64))


def mobilisation(ds: xr.Dataset) -> np.ndarray:
    """float64 (C,): |ft| / (mu fn) of each contact (NaN where mu fn is not positive)."""
    mu, mu_bottom = coefficients(ds)
    b = np.asarray(ds["b"].values)
    limit = np.where(b < 0, mu_bottom, mu) * np.asarray(ds["fn"].values, dtype=np.float64)
    out = np.full(limit.shape, np.nan)
    np.divide(np.abs(ds["ft"].values), limit, out=out, where=limit > 0)
    return out


def contact_numbers(ds: xr.Dataset, least: int = RATTLER_CONTACTS) -> tuple[np.ndarray, np.ndarray]:
    """(z, rattler): int64 (N,) contacts with non-rattlers and the bottom; bool (N,) rattlers.

    Rattlers are removed recursively (see the module doc); a rattler's z is its count
    when it was removed.
    """
    n = ds.sizes["particle"]
    a, b = _ab(ds)
    pair = b >= 0
    pa, pb = a[pair], b[pair]
    bottom = np.bincount(a[~pair], minlength=n)
    alive = np.ones(n, dtype=bool)
    while True:
        keep = alive[pa] & alive[pb]
        z = bottom + np.bincount(pa[keep], minlength=n) + np.bincount(pb[keep], minlength=n)
        fresh = alive & (z < least)
        if not fresh.any():
            return z.astype(np.int64), ~alive
        alive &= ~fresh


def region_contacts(ds: xr.Dataset, members: np.ndarray) -> np.ndarray:
    """bool (C,): the contacts with at least one particle in ``members`` (bool (N,))."""
    a, b = _ab(ds)
    inside = members[a].copy()
    pair = b >= 0
    inside[pair] |= members[b[pair]]
    return inside


def normal_direction(
    fx: np.ndarray, fz: np.ndarray, fn: np.ndarray, ft: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The line of centres of contacts, from b to a, up to a positive factor: (n_x, n_z).

    F = fn n + ft t with t = (-n_z, n_x) is, in complex notation, F = (fn + i ft) n, so
    n |F|^2 = F (fn - i ft).  (0, 0) where the contact carries no force.
    """
    fx, fz, fn, ft = (np.asarray(v, dtype=np.float64) for v in (fx, fz, fn, ft))
    return fx * fn + fz * ft, fz * fn - fx * ft


__all__ = [
    "FRICTION_CONTACT_VARS",
    "RATTLER_CONTACTS",
    "coefficients",
    "contact_numbers",
    "is_frictional",
    "mobilisation",
    "normal_direction",
    "region_contacts",
]
