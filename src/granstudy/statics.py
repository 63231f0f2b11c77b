"""The static test on the Python side: net forces from a contact list, and the residual.

The packing's verification (:mod:`granstudy.packing`), the checker
(:mod:`granstudy.check`) and the Newton polish (:mod:`granstudy.newton`) measure
a pile's balance with these; the kernels' own residual is
:func:`granstudy.engine.forces.max_residual`, the same number.
"""

from __future__ import annotations

import numpy as np

from .params import G


def net_forces(a, b, fx, fz, mass) -> np.ndarray:
    """Net force on every particle from a contact list plus gravity, float64 (N, 2) (m0 g).

    Parameters
    ----------
    a, b : int (C,)
        The contacts' particles; ``b = -1`` is the bottom.
    fx, fz : float (C,)
        The force on ``a`` by ``b`` (m0 g); ``b`` feels the opposite.
    mass : float (N,)
        The particles' masses (m0).
    """
    a, b, fx, fz = (np.asarray(v) for v in (a, b, fx, fz))
    mass = np.asarray(mass, dtype=float)
    n = mass.size
    inner = b >= 0
    net_x = np.bincount(a, fx, n) - np.bincount(b[inner], fx[inner], n)
    net_z = np.bincount(a, fz, n) - np.bincount(b[inner], fz[inner], n)
    return np.stack([net_x, net_z - mass * G], axis=1)


def scaled_forces(force, mass) -> np.ndarray:
    """|F_i| / (m_i g) of forces float (N, 2) (m0 g) on particles of masses (N,): float64 (N,)."""
    force = np.asarray(force, dtype=float)
    return np.hypot(force[:, 0], force[:, 1]) / (np.asarray(mass, dtype=float) * G)


def static_residual(contacts, mass) -> float:
    """max_i |net force_i| / (m_i g) of a contact list (``a b fx fz``): the static test."""
    net = net_forces(contacts.a, contacts.b, contacts.fx, contacts.fz, mass)
    return float(np.max(scaled_forces(net, mass)))


def net_torques(a, b, ft, radius) -> np.ndarray:
    """Net torque on every disk from a frictional contact list, float64 (N,) (m0 g d).

    Each contact's tangential component ``ft`` (the force on ``a`` is fn n + ft t,
    t = (-n_z, n_x)) turns ``a`` by -r_a ft and ``b`` by -r_b ft: the lever arm is the
    radius, as in LAMMPS (docs/model.md#friction); the bottom (``b = -1``) turns nothing.
    """
    a, b, ft = (np.asarray(v) for v in (a, b, ft))
    radius = np.asarray(radius, dtype=float)
    n = radius.size
    inner = b >= 0
    return -(
        np.bincount(a, radius[a] * ft, n) + np.bincount(b[inner], radius[b[inner]] * ft[inner], n)
    )


def torque_residual(contacts, mass, radius) -> float:
    """max_i |net torque_i| / (m_i g d) of a frictional contact list (d = 1)."""
    torque = net_torques(contacts.a, contacts.b, contacts.ft, radius)
    return float(np.max(np.abs(torque) / (np.asarray(mass, dtype=float) * G)))
