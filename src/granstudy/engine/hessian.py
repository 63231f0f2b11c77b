"""The Hessian of the static energy, for the Newton polish (:mod:`granstudy.newton`).

E = sum_i m_i g z_i + sum over contacts (2/5) K delta^(5/2).  A contact whose
energy V depends on a distance rho along the unit normal n (rho = |p_i - p_j| for
a pair, the distance to the arc's centre for an arc, z for the flat bottom) adds
the block

    V''(rho) n n^T + (V'(rho) / rho) (I - n n^T)

with V'' = dF/d(delta) = 1.5 K sqrt(delta) (the stiffness) and V' = -F when delta
shrinks as rho grows (pairs, a convex arc) or +F when it grows (a concave arc): the
second term is the geometric stiffness of a loaded contact, negative across a
pressed pair.  The flat bottom adds the stiffness to zz alone.  Gravity is linear
and adds nothing.  Degrees of freedom: 2 i is x_i, 2 i + 1 is z_i.
"""

import numpy as np

from ._jit import jit
from .hertz import bottom_contact, hertz, min_image
from .records import ARC_RADIUS, ARC_SENSE, PAIR_K, PAIR_REACH


@jit
def _block(rows, cols, vals, at, a, b, sign, kn, kt, nx, nz):
    """Write sign x (kn n n^T + kt (I - n n^T)) at (a, b), 4 entries from ``at``; return at + 4."""
    xx = kn * nx * nx + kt * (1.0 - nx * nx)
    xz = (kn - kt) * nx * nz
    zz = kn * nz * nz + kt * (1.0 - nz * nz)
    rows[at], cols[at], vals[at] = 2 * a, 2 * b, sign * xx
    rows[at + 1], cols[at + 1], vals[at + 1] = 2 * a, 2 * b + 1, sign * xz
    rows[at + 2], cols[at + 2], vals[at + 2] = 2 * a + 1, 2 * b, sign * xz
    rows[at + 3], cols[at + 3], vals[at + 3] = 2 * a + 1, 2 * b + 1, sign * zz
    return at + 4


@jit
def hessian_triplets(grains, box, law, lists):
    """The Hessian of the static energy as COO triplets (duplicates to be summed).

    Parameters
    ----------
    grains : records.Grains
    box : records.Box
    law : records.Law
        The bottom's Hertz constant; the pairs' are in the pair list.
    lists : records.Lists
        Every pair and bottom candidate in contact must be listed.

    Returns
    -------
    rows, cols : int64 (M,)
    vals : float64 (M,)
        Entries of the 2N x 2N Hessian (m0 g / d), M = 16 per touching pair and
        4 per bottom contact.
    """
    pos, radius = grains.pos, grains.radius
    width, arcs, bottom_top = box.width, box.arcs, box.top
    n_arcs = arcs.shape[0]
    capacity = 16 * lists.n_pairs + 4 * lists.n_bottom * max(n_arcs, 1)
    rows = np.empty(capacity, dtype=np.int64)
    cols = np.empty(capacity, dtype=np.int64)
    vals = np.empty(capacity)
    at = 0
    for p in range(lists.n_pairs):
        i = lists.pair_idx[p, 0]
        j = lists.pair_idx[p, 1]
        dx = min_image(pos[i, 0] - pos[j, 0], width)
        dz = pos[i, 1] - pos[j, 1]
        d = np.sqrt(dx * dx + dz * dz)
        overlap = lists.pair_par[p, PAIR_REACH] - d
        if overlap <= 0.0:
            continue
        fn, kn = hertz(lists.pair_par[p, PAIR_K], overlap)
        nx, nz, kt = dx / d, dz / d, -fn / d
        at = _block(rows, cols, vals, at, i, i, 1.0, kn, kt, nx, nz)
        at = _block(rows, cols, vals, at, j, j, 1.0, kn, kt, nx, nz)
        at = _block(rows, cols, vals, at, i, j, -1.0, kn, kt, nx, nz)
        at = _block(rows, cols, vals, at, j, i, -1.0, kn, kt, nx, nz)
    for b in range(lists.n_bottom):
        i = lists.bottom_idx[b]
        r = radius[i]
        if pos[i, 1] - r - bottom_top > lists.skin:
            continue
        if n_arcs == 0:
            overlap = r - pos[i, 1]
            if overlap > 0.0:
                kn = hertz(law.bottom_stiffness * np.sqrt(r), overlap)[1]
                at = _block(rows, cols, vals, at, i, i, 1.0, kn, 0.0, 0.0, 1.0)
            continue
        for a in range(n_arcs):
            overlap, nx, nz, kk = bottom_contact(
                pos[i, 0], pos[i, 1], r, width, law.bottom_stiffness, arcs, a
            )
            if overlap <= 0.0 or (nx == 0.0 and nz == 0.0):
                continue
            fn, kn = hertz(kk, overlap)
            big_r = arcs[a, ARC_RADIUS]
            if arcs[a, ARC_SENSE] > 0:  # convex, rho = r + R - delta
                kt = -fn / (r + big_r - overlap)
            else:  # concave: rho = R - r + delta
                kt = fn / (big_r - r + overlap)
            at = _block(rows, cols, vals, at, i, i, 1.0, kn, kt, nx, nz)
    return rows[:at], cols[:at], vals[:at]
