"""The contact list of a frictional packing: every contact once, with its static force."""

import numpy as np

from ._jit import jit
from .friction import contact_constants, contact_force
from .hertz import bottom_contact, bottom_pieces, pair_geometry
from .neighbours import build_pairs
from .records import N_PAIR_COLUMNS, PAIR_K, PAIR_MEFF, FrictionalContactList
from .tangential import load_history

#: A contact counts as sliding (fully mobilised) when |f_t| is within this fraction of mu f_n:
#: a quench ends with |f_t| a little below the limit at the contacts that slid last
#: (measured: gaps of 1e-7 to 1e-5 m g at mu = 0.5, N = 1180), never exactly on it.
SLIDING_FRACTION = 1e-6


@jit
def frictional_contact_list(grains, box, law, friction, history):
    """All contacts with overlap > 0 and their static (undamped) frictional forces.

    Parameters
    ----------
    grains : records.Grains
        Positions with x in [0, W), radii and masses (the velocities are not used:
        the forces are those of the state at rest).
    box : records.Box
    law : records.Law
    friction : records.Friction
    history : records.History
        The contacts' tangential displacements (not changed).

    Returns
    -------
    records.FrictionalContactList
    """
    pos, radius, mass = grains.pos, grains.radius, grains.mass
    n = pos.shape[0]
    pair_idx = np.empty((8 * n, 2), dtype=np.int64)
    pair_par = np.empty((8 * n, N_PAIR_COLUMNS))
    n_pairs, pair_idx, pair_par = build_pairs(
        pos, radius, mass, box.width, 0.0, law.stiffness, pair_idx, pair_par
    )
    xi = np.zeros((n_pairs, 2))
    load_history(pair_idx, n_pairs, history, xi)
    pieces = bottom_pieces(box.arcs)
    bottom_xi = history.bottom.reshape(n * pieces, 2).copy()
    size = n_pairs + n * pieces
    out = _empty(size)
    pairs = contact_constants(friction, law.stiffness, 0.0, 0.0, friction.mu)
    c = 0
    for p in range(n_pairs):
        i, j, dx, dz, d, overlap = pair_geometry(p, pos, pair_idx, pair_par, box.width)
        if overlap > 0.0:
            geometry = (dx / d, dz / d, overlap, pair_par[p, PAIR_K], pair_par[p, PAIR_MEFF])
            force = contact_force(pairs, geometry, (0.0, 0.0, 0.0), xi, p, 0.0, False)
            _record(out, c, (i, j, -1), geometry, force, friction.mu, xi[p])
            c += 1
    bottom = contact_constants(friction, law.bottom_stiffness, 0.0, 0.0, friction.bottom_mu)
    for i in range(n):
        for a in range(pieces):
            overlap, nx, nz, kk = bottom_contact(
                pos[i, 0], pos[i, 1], radius[i], box.width, law.bottom_stiffness, box.arcs, a
            )
            if overlap > 0.0 and not (nx == 0.0 and nz == 0.0):
                geometry = (nx, nz, overlap, kk, mass[i])
                row = i * pieces + a
                force = contact_force(bottom, geometry, (0.0, 0.0, 0.0), bottom_xi, row, 0.0, False)
                _record(out, c, (i, -1, a), geometry, force, friction.bottom_mu, bottom_xi[row])
                c += 1
    a_, b_, fx, fz, ov, arc, fn, ft, xs, sliding = out
    return FrictionalContactList(
        a_[:c].copy(),
        b_[:c].copy(),
        fx[:c].copy(),
        fz[:c].copy(),
        ov[:c].copy(),
        arc[:c].copy(),
        fn[:c].copy(),
        ft[:c].copy(),
        xs[:c].copy(),
        sliding[:c].copy(),
    )


@jit
def _empty(size):
    """Work arrays of a :class:`.records.FrictionalContactList` of up to ``size`` contacts."""
    return (
        np.empty(size, dtype=np.int64),
        np.empty(size, dtype=np.int64),
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size, dtype=np.int64),
        np.empty(size),
        np.empty(size),
        np.empty(size),
        np.empty(size, dtype=np.bool_),
    )


@jit
def _record(out, c, bodies, geometry, force, mu, xi):
    """Write contact ``c`` into ``out``.

    ``bodies`` is (a, b, arc): b = -1 is the bottom, touched on piece ``arc`` (-1 for
    pairs); ``force`` is what :func:`.friction.contact_force` returned, ``xi`` (2,)
    the contact's displacement after it.
    """
    a_, b_, fx, fz, ov, arcs, fn, ft, xs, sliding = out
    nx, nz, overlap, _, _ = geometry
    fx_c, fz_c, fn_c, ft_c, _, _, _ = force
    a_[c], b_[c], arcs[c] = bodies
    fx[c] = fx_c
    fz[c] = fz_c
    ov[c] = overlap
    fn[c] = fn_c
    ft[c] = ft_c
    xs[c] = nx * xi[1] - nz * xi[0]
    # a frictionless contact (mu = 0, e.g. a frictionless bottom) is not counted as sliding
    sliding[c] = mu > 0.0 and abs(ft_c) >= (1.0 - SLIDING_FRACTION) * mu * fn_c
