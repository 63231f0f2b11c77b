"""Frictional packing Datasets for the analysis tests.

- :func:`frictional_dataset`: the Dataset of a frictional :class:`granstudy.packing.Packing`
  as the packing file holds it (:func:`granstudy.dataset.packing_to_dataset`,
  docs/data.md#friction).
- :func:`real_frictional`: a small frictional packing made by the real protocol (cached).
- :func:`hand_frictional`: disks and contacts given by hand, with chosen fn, ft and
  sliding flags: the total force (fx, fz) = fn n + ft t follows from the geometry, for
  known answers.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import xarray as xr

from granstudy.dataset import packing_to_dataset
from granstudy.packing import Packing, disk_mass, make_packing
from granstudy.params import Friction, Scenario

#: A small frictional scenario: mu = 0.5 between disks, 0.3 on the bottom.
SMALL_FRICTIONAL = Scenario(
    "small_frictional",
    n_particles=120,
    width=10.0,
    friction=Friction(mu=0.5, bottom_mu=0.3),
)


def frictional_dataset(packing: Packing) -> xr.Dataset:
    """The Dataset of a frictional packing, as its file holds it."""
    assert packing.scenario.frictional
    return packing_to_dataset(packing)


@cache
def _real(scenario: Scenario, seed: int) -> xr.Dataset:
    return frictional_dataset(make_packing(scenario, seed))


def real_frictional(seed: int = 0, scenario: Scenario = SMALL_FRICTIONAL) -> xr.Dataset:
    """A small static frictional packing made by the real protocol (a fresh copy)."""
    return _real(scenario, seed).copy(deep=True)


def hand_frictional(
    x,
    z,
    radius,
    contacts,
    width: float = 20.0,
    mu: float = 0.5,
    bottom_mu: float | None = None,
    seed: int = 0,
) -> xr.Dataset:
    """Disks at (x, z) on a flat bottom with the given contacts, as a frictional Dataset.

    ``contacts``: rows (a, b, fn, ft, sliding), b = -1 the bottom.  n is the unit
    vector from b's centre (the bottom: its contact point, straight below a) to a's
    centre (minimum image in x), t = (-n_z, n_x), and the force on a by b is
    fn n + ft t.  The overlap is r_a + r_b - distance (the bottom: r_a - z_a).
    Not a static packing: the analysis does not need one.
    """
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    radius = np.broadcast_to(np.asarray(radius, dtype=float), x.shape).copy()
    rows = np.array([c[:4] for c in contacts], dtype=float).reshape(-1, 4)
    a, b = rows[:, 0].astype(np.int64), rows[:, 1].astype(np.int64)
    fn, ft = rows[:, 2], rows[:, 3]
    pair = b >= 0
    bb = np.where(pair, b, 0)
    dx = np.where(pair, (x[a] - x[bb] + width / 2) % width - width / 2, 0.0)
    dz = np.where(pair, z[a] - z[bb], z[a])
    dist = np.hypot(dx, dz)
    nx, nz = dx / dist, dz / dist
    overlap = np.where(pair, radius[a] + radius[bb] - dist, radius[a] - z[a])
    return xr.Dataset(
        {
            "x": ("particle", x),
            "z": ("particle", z),
            "radius": ("particle", radius),
            "mass": ("particle", disk_mass(radius)),
            "h": ("particle", z),
            "a": ("contact", a),
            "b": ("contact", b),
            "fx": ("contact", fn * nx - ft * nz),
            "fz": ("contact", fn * nz + ft * nx),
            "overlap": ("contact", overlap),
            "arc": ("contact", np.where(pair, -1, 0)),
            "fn": ("contact", fn),
            "ft": ("contact", ft),
            "sliding": ("contact", np.array([int(c[4]) for c in contacts], dtype=np.int8)),
        },
        attrs={
            "scenario": "hand",
            "seed": seed,
            "bottom": "flat",
            "friction_mu": float(mu),
            "friction_bottom_mu": float(mu if bottom_mu is None else bottom_mu),
        },
    )


def frictionless(ds: xr.Dataset) -> xr.Dataset:
    """The same contacts without their frictional variables and attributes."""
    out = ds.drop_vars([v for v in ("fn", "ft", "sliding", "tangential_displacement") if v in ds])
    for key in ("friction_mu", "friction_bottom_mu"):
        out.attrs.pop(key, None)
    return out
