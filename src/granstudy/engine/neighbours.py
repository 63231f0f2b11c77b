"""Verlet neighbour list built from a cell list, periodic in x.

A pair (i, j) enters the list when its minimum-image distance is below
r_i + r_j + skin.  The list stays valid until some particle has moved more than
skin / 2 since it was built (then no unlisted pair can touch).
"""

import numpy as np

from ._jit import jit

N_PAIR_PAR = 4


@jit
def wrap_x(pos, width):
    """Map every x into [0, width) in place."""
    for i in range(pos.shape[0]):
        x = pos[i, 0] % width
        if x >= width:  # -tiny % width can round to width
            x -= width
        pos[i, 0] = x


@jit
def build_pairs(pos, radius, mass, width, skin, stiffness, pair_idx, pair_par):
    """Fill the pair list; return (n_pairs, pair_idx, pair_par), growing the arrays if needed.

    Parameters
    ----------
    pos : float64 (N, 2)
        Positions, x already wrapped into [0, width).
    radius, mass : float64 (N,)
    width, skin, stiffness : float
        Period W, Verlet skin, Hertz stiffness k.
    pair_idx : int64 (P_cap, 2), pair_par : float64 (P_cap, 4)
        Storage to reuse; replaced by larger arrays when full.
    """
    count = _fill_pairs(pos, radius, mass, width, skin, stiffness, pair_idx, pair_par)
    if count > pair_idx.shape[0]:
        cap = count + count // 2 + 16
        pair_idx = np.empty((cap, 2), dtype=np.int64)
        pair_par = np.empty((cap, N_PAIR_PAR))
        count = _fill_pairs(pos, radius, mass, width, skin, stiffness, pair_idx, pair_par)
    return count, pair_idx, pair_par


@jit
def _fill_pairs(pos, radius, mass, width, skin, stiffness, pair_idx, pair_par):
    """Write the pairs into the arrays while they fit; return how many there are.

    (Growing the arrays inside this loop would make numba reload them on every
    iteration: five times slower.)
    """
    n = pos.shape[0]
    rmax = 0.0
    zmin = np.inf
    zmax = -np.inf
    for i in range(n):
        rmax = max(rmax, radius[i])
        zmin = min(zmin, pos[i, 1])
        zmax = max(zmax, pos[i, 1])
    cell = 2.0 * rmax + skin
    ncx = int(width / cell)
    ncz = int((zmax - zmin) / cell) + 1
    # linked cells: head[c] is the first particle of cell c, nxt[i] the next one
    head = -np.ones(ncx * ncz, dtype=np.int64)
    nxt = np.empty(n, dtype=np.int64)
    cx = np.empty(n, dtype=np.int64)
    cz = np.empty(n, dtype=np.int64)
    for i in range(n):
        a = int(pos[i, 0] / width * ncx)
        if a >= ncx:
            a = ncx - 1
        b = int((pos[i, 1] - zmin) / cell)
        if b >= ncz:
            b = ncz - 1
        cx[i] = a
        cz[i] = b
        c = b * ncx + a
        nxt[i] = head[c]
        head[c] = i
    half = 0.5 * width
    cap = pair_idx.shape[0]
    count = 0
    for i in range(n):
        for dcz in range(-1, 2):
            b = cz[i] + dcz
            if b < 0 or b >= ncz:
                continue
            for dcx in range(-1, 2):
                a = (cx[i] + dcx) % ncx
                j = head[b * ncx + a]
                while j >= 0:
                    if j > i:
                        dx = pos[i, 0] - pos[j, 0]
                        if dx > half:
                            dx -= width
                        elif dx < -half:
                            dx += width
                        dz = pos[i, 1] - pos[j, 1]
                        reach = radius[i] + radius[j] + skin
                        if dx * dx + dz * dz < reach * reach:
                            if count < cap:
                                reff = radius[i] * radius[j] / (radius[i] + radius[j])
                                meff = mass[i] * mass[j] / (mass[i] + mass[j])
                                kk = stiffness * np.sqrt(reff)
                                pair_idx[count, 0] = i
                                pair_idx[count, 1] = j
                                pair_par[count, 0] = kk
                                pair_par[count, 1] = meff
                                pair_par[count, 2] = radius[i] + radius[j]
                                pair_par[count, 3] = (kk / meff) ** 4
                            count += 1
                    j = nxt[j]
    return count


@jit
def max_displacement_sq(pos, ref):
    """Largest squared displacement of any particle since ``ref`` (unwrapped x)."""
    m = 0.0
    for i in range(pos.shape[0]):
        dx = pos[i, 0] - ref[i, 0]
        dz = pos[i, 1] - ref[i, 1]
        d2 = dx * dx + dz * dz
        if d2 > m:
            m = d2
    return m
