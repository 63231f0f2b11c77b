"""Tiny packings for the analysis tests, built by hand or by the real protocol.

- :func:`packing_dataset`: a contract-conforming Dataset from centres and radii;
  the contact list (every overlap > 0) and the undamped Hertz forces are computed
  exactly by brute force, the static residual from them (:func:`hand_packing`: the
  same as a Packing).
- :func:`hex_crystal`, :func:`column`, :func:`rest_height`: positions of exactly
  static arrangements (forces solved from the force balance), for known weights.
- :func:`real_packing`: a small packing made by :func:`granstudy.packing.make_packing`
  (cached per scenario and seed; a fresh copy each call).
- :func:`synthetic_stats`: the statistics of synthetic packings drawn from a known
  distribution (n_c, weights, forces), for the tests of the significance of shifts.
"""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import xarray as xr

from granstudy.analysis import AnalysisParams
from granstudy.analysis.stats import quantity_stats
from granstudy.check import brute_force_pairs
from granstudy.dataset import packing_to_dataset
from granstudy.engine.records import ContactList
from granstudy.geometry import BottomProfile
from granstudy.packing import Packing, RunLog, disk_mass, make_packing, static_residual
from granstudy.params import Bottom, G, Material, Protocol, Scenario

#: Scenario of the small flat-bottom real packings.
SMALL_FLAT = Scenario("small_flat", n_particles=60, width=8.0)
#: Scenario of the small curved-bottom real packings: hill on [0, 6), valley on [6, 12).
SMALL_CURVED = Scenario(
    "small_curved",
    n_particles=120,
    width=12.0,
    radius_min=0.49,
    radius_max=0.51,
    bottom=Bottom("arcs", arc_radius=6.0),
)


def _bisect(fun, lo: float, hi: float, iterations: int = 200) -> float:
    """Root of a monotonic ``fun`` on [lo, hi] (signs differ at the ends)."""
    f_lo = fun(lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        f_mid = fun(mid)
        if (f_mid > 0) == (f_lo > 0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _bottom_forces(profile: BottomProfile, stiffness: float, x: float, z: float, r: float):
    """[(arc, overlap, fx, fz)] of one disk's bottom contacts."""
    found = []
    for arc, overlap, nx, nz in profile.contacts(x, z, r):
        reff = float(profile.effective_radius(np.array(r), np.array(arc)))
        fn = stiffness * np.sqrt(reff) * overlap**1.5
        found.append((arc, overlap, fn * nx, fn * nz))
    return found


def packing_dataset(
    x,
    z,
    radius,
    width: float,
    bottom: Bottom | None = None,
    deformation: float = 1e-3,
    name: str = "factory",
    seed: int = 0,
    force_tol: float = 1e-9,
) -> xr.Dataset:
    """The Dataset of disks at (x, z) with radii ``radius`` on ``bottom`` (default flat).

    The contacts are every overlap > 0 (brute force, minimum image in x), with
    undamped Hertz forces; ``max_residual`` is computed from them.  The Dataset
    follows the per-packing contract when the arrangement is static to ``force_tol``.
    """
    return packing_to_dataset(
        hand_packing(x, z, radius, width, bottom, deformation, name, seed, force_tol)
    )


def hand_packing(
    x,
    z,
    radius,
    width: float,
    bottom: Bottom | None = None,
    deformation: float = 1e-3,
    name: str = "factory",
    seed: int = 0,
    force_tol: float = 1e-9,
) -> Packing:
    """The Packing of :func:`packing_dataset` (frictionless grains)."""
    x = np.asarray(x, dtype=float) % width
    z = np.asarray(z, dtype=float)
    radius = np.broadcast_to(np.asarray(radius, dtype=float), x.shape).copy()
    bottom = Bottom() if bottom is None else bottom
    scenario = Scenario(
        name,
        n_particles=x.size,
        width=width,
        radius_min=float(radius.min()),
        radius_max=float(radius.max()),
        bottom=bottom,
        material=Material(deformation=deformation),
        protocol=Protocol(force_tol=force_tol),
    )
    profile = BottomProfile.from_bottom(bottom, width)
    k = scenario.material.stiffness
    mass = disk_mass(radius)

    i, j, dx, dz, overlap = brute_force_pairs(x, z, radius, width)
    dist = np.hypot(dx, dz)
    fn = k * np.sqrt(radius[i] * radius[j] / (radius[i] + radius[j])) * overlap**1.5
    rows = [
        (int(p), int(q), f * ddx / d, f * ddz / d, o, -1)
        for p, q, ddx, ddz, d, f, o in zip(i, j, dx, dz, dist, fn, overlap)
    ]
    for p in range(x.size):
        for arc, o, fx, fz in _bottom_forces(
            profile, scenario.bottom_stiffness, x[p], z[p], radius[p]
        ):
            rows.append((p, -1, fx, fz, o, arc))
    cols = list(zip(*rows)) if rows else [()] * 6
    contacts = ContactList(
        np.array(cols[0], dtype=np.int64),
        np.array(cols[1], dtype=np.int64),
        np.array(cols[2], dtype=float),
        np.array(cols[3], dtype=float),
        np.array(cols[4], dtype=float),
        np.array(cols[5], dtype=np.int64),
    )
    residual = static_residual(contacts, mass)
    log = RunLog(0.0, 0, 0, True, 0, 0.0, 0.0, 0.0)
    return Packing(
        scenario,
        seed,
        profile,
        np.stack([x, z], axis=1),
        radius,
        mass,
        z - profile.height(x),
        contacts,
        residual,
        log,
    )


def stiffness(deformation: float = 1e-3) -> float:
    """Hertz k for ``deformation``."""
    return Material(deformation=deformation).stiffness


#: The bottom's stiffness ratio of the default ``Bottom()``, which the factories' datasets get.
BOTTOM_RATIO = Bottom().stiffness_ratio


def rest_height(
    profile: BottomProfile, x: float, r: float, load: float, deformation: float = 1e-3
) -> float:
    """Height z at which the bottom pushes a disk at x up with ``load`` (m0 g).

    Meant for symmetric spots (a hill top, a valley floor, a symmetric cusp), where
    the bottom force is vertical.
    """
    k = stiffness(deformation) * BOTTOM_RATIO
    base = float(profile.height(np.array(x)))

    def excess(z: float) -> float:
        return sum(f[3] for f in _bottom_forces(profile, k, x, z, r)) - load

    return _bisect(excess, base, base + 3 * r)


def column(n: int, r: float = 0.5, x0: float = 4.0, deformation: float = 1e-3):
    """A vertical stack of n equal disks on a flat bottom, exactly static.

    Returns (x, z, radius): the disk k from the bottom carries (n - k) m g.
    """
    k = stiffness(deformation)
    m = float(disk_mass(np.array(r)))
    z = np.empty(n)
    z[0] = r - (n * m * G / (BOTTOM_RATIO * k * np.sqrt(r))) ** (2 / 3)
    k_pair = k * np.sqrt(r / 2)
    for q in range(n - 1):
        delta = ((n - q - 1) * m * G / k_pair) ** (2 / 3)
        z[q + 1] = z[q] + 2 * r - delta
    return np.full(n, x0), z, np.full(n, r)


def hex_crystal(
    n_x: int = 6, n_rows: int = 5, r: float = 0.5, squeeze: float = 1e-3, deformation: float = 1e-3
):
    """A hexagonal crystal of equal disks on a flat bottom, exactly static.

    Rows of ``n_x`` disks at spacing s = 2 r (1 - squeeze), so neighbours in a row
    overlap slightly (exactly horizontal contacts); row q + 1 sits in the hollows
    of row q.  The overlap of each diagonal contact is solved so that its vertical
    component carries half the weight above: a disk in row q (from the bottom)
    has W = (n_rows - q) m g, and the bottom pushes each bottom disk with n_rows m g.

    Returns (x, z, radius, width, row).
    """
    k = stiffness(deformation)
    m = float(disk_mass(np.array(r)))
    s = 2 * r * (1 - squeeze)
    width = n_x * s
    k_pair = k * np.sqrt(r / 2)
    zrow = np.empty(n_rows)
    zrow[0] = r - (n_rows * m * G / (BOTTOM_RATIO * k * np.sqrt(r))) ** (2 / 3)
    for q in range(n_rows - 1):
        carried = 0.5 * (n_rows - q - 1) * m * G

        def excess(delta: float, carried: float = carried) -> float:
            d = 2 * r - delta
            return k_pair * delta**1.5 * np.sqrt(d * d - s * s / 4) / d - carried

        delta = _bisect(excess, 0.0, 0.5 * r)
        d = 2 * r - delta
        zrow[q + 1] = zrow[q] + np.sqrt(d * d - s * s / 4)
    row = np.repeat(np.arange(n_rows), n_x)
    col = np.tile(np.arange(n_x), n_rows)
    x = (col + 0.5 * (row % 2) + 0.25) * s
    return x, zrow[row], np.full(x.size, r), width, row


@cache
def _real(scenario: Scenario, seed: int) -> xr.Dataset:
    return packing_to_dataset(make_packing(scenario, seed))


def real_packing(seed: int = 0, scenario: Scenario = SMALL_FLAT) -> xr.Dataset:
    """A small static packing made by the real protocol (a fresh copy)."""
    return _real(scenario, seed).copy(deep=True)


def with_seed(ds: xr.Dataset, seed: int) -> xr.Dataset:
    """A copy of a packing Dataset that claims another seed (for merge tests)."""
    out = ds.copy(deep=True)
    out.attrs["seed"] = int(seed)
    return out


def synthetic_stats(
    rng: np.random.Generator,
    seeds,
    p_bottom=(0.05, 0.9, 0.05),
    p_bulk=(0.05, 0.45, 0.4, 0.1),
    shape_bottom: float = 6.0,
    shape_bulk: float = 4.0,
    params=None,
    clustering: float = 50.0,
    outlier: tuple[int, tuple] | None = None,
) -> xr.Dataset:
    """The statistics of synthetic packings drawn from a known distribution.

    Each packing (one per seed) has 24 bottom-layer disks (h = 0.5) and 200 bulk disks
    (h uniform on (10, 30)) and 300 bulk contacts.  A packing draws its own n_c
    probabilities from a Dirichlet distribution around ``p_bottom`` / ``p_bulk``
    (concentration ``clustering``: the disks of one packing are correlated), the n_c
    of its disks from them, and weights W = <W>(h) G / shape with G gamma-distributed
    (so <w^2> = 1 + 1 / shape within a height), <W>(h) = 1 bottom, 16 + (h - 10) bulk;
    contact forces |F| gamma(2) at uniform angles.  Two calls with the same arguments
    and different ``rng`` draw two samples of one distribution.  ``outlier`` = (i, p):
    packing i draws the n_c of its bulk disks from the probabilities p instead.
    """
    params = AnalysisParams(bootstrap_samples=20) if params is None else params
    seeds = np.asarray(seeds, dtype=np.int64)
    r, n_b, n_k, n_f = seeds.size, 24, 200, 300
    parts = {"h": [], "weight": [], "n_c": [], "real": [], "layer": []}
    for i in range(r):
        pb = rng.dirichlet(clustering * np.asarray(p_bottom, float))
        pk = rng.dirichlet(clustering * np.asarray(p_bulk, float))
        if outlier is not None and outlier[0] == i:
            pk = np.asarray(outlier[1], float) / np.sum(outlier[1])
        h = np.concatenate([np.full(n_b, 0.5), rng.uniform(10.0, 30.0, n_k)])
        mean = np.where(h < 1, 1.0, 16.0 + (h - 10.0))
        shape = np.where(h < 1, shape_bottom, shape_bulk)
        parts["h"].append(h)
        parts["weight"].append(mean * rng.gamma(shape) / shape)
        parts["n_c"].append(
            np.concatenate([rng.choice(pb.size, n_b, p=pb), rng.choice(pk.size, n_k, p=pk)])
        )
        parts["real"].append(np.full(n_b + n_k, i))
        parts["layer"].append(h < 1)
    h, weight, n_c, real, layer = (
        np.concatenate(parts[k]) for k in ("h", "weight", "n_c", "real", "layer")
    )
    force = rng.gamma(2.0, 0.5, r * n_f)
    angle = rng.uniform(0.0, np.pi, r * n_f)
    q = xr.Dataset(
        {
            "h": ("particle", h),
            "weight": ("particle", weight),
            "n_c": ("particle", n_c.astype(np.int64)),
            "fx": ("contact", force * np.cos(angle)),
            "fz": ("contact", force * np.sin(angle)),
        }
    )
    regions = {"bulk": (h > 10) & (h < 30), "bottom_layer": layer}
    sets = {"bulk": np.ones(r * n_f, dtype=bool)}
    creal = np.repeat(np.arange(r), n_f)
    ds = quantity_stats(q, regions, sets, (r, real, creal), seeds, params)
    ds.attrs = {
        "scenario": "synthetic",
        "n_realizations": r,
        "analysis_params": json.dumps(params.to_dict(), sort_keys=True),
    }
    return ds
