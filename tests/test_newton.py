"""The quench's Newton polish and its Hessian.

The Hessian is checked against central differences of the kernels' forces (every
kind of contact: pairs, the flat bottom, convex and concave arcs, cusps); the
polish against the analytic rest of a disk on the bottom and of a column, and
against the naive net forces of random piles.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import naive
from engine_setup import (
    K_BOTTOM,
    PROFILES,
    SKIN,
    WIDTH,
    box,
    fire,
    forces,
    gas,
    grains,
    law,
    naive_arcs,
    profile_of,
)
from granstudy.engine.forces import undamped
from granstudy.engine.hessian import hessian_triplets
from granstudy.engine.neighbours import set_up_lists
from granstudy.newton import newton_polish
from granstudy.packing import disk_mass
from granstudy.params import Bottom, G


def hessian(pos, radius, profile, k_bottom=K_BOTTOM):
    state, container = grains(pos.copy(), radius), box(profile)
    contact_law = undamped(law(k_bottom=k_bottom))
    lists = set_up_lists(state, container, contact_law, SKIN, 8 * len(radius))
    rows, cols, vals = hessian_triplets(state, container, contact_law, lists)
    n = 2 * len(radius)
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n)).toarray()


def numeric_hessian(pos, radius, profile, k_bottom=K_BOTTOM, h=1e-7):
    """-dF/dx by central differences of the kernels' static forces."""
    n = 2 * len(radius)
    out = np.empty((n, n))
    for k in range(n):
        plus, minus = pos.copy(), pos.copy()
        plus.flat[k] += h
        minus.flat[k] -= h
        f_plus = forces(plus, None, radius, WIDTH, G, 0.0, profile, bounds=False, k_bottom=k_bottom)
        f_minus = forces(
            minus, None, radius, WIDTH, G, 0.0, profile, bounds=False, k_bottom=k_bottom
        )
        out[:, k] = -(f_plus[0] - f_minus[0]).ravel() / (2 * h)
    return out


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_hessian_is_minus_the_derivative_of_the_forces(rng, name):
    """A FIRE-made random pile (pairs and bottom contacts under load), every profile."""
    profile = profile_of(PROFILES[name])
    pos, _, radius = gas(rng, 30, WIDTH, profile.max_height + 0.7, 8.0, 0.0)
    assert fire(pos, radius, profile, force_tol=1e-6, k_bottom=K_BOTTOM).residual <= 1e-6
    exact = hessian(pos, radius, profile)
    numeric = numeric_hessian(pos, radius, profile)
    scale = np.max(np.abs(exact))
    assert np.count_nonzero(np.abs(exact) > 1e-6 * scale) > 4 * len(radius)  # many contacts
    np.testing.assert_allclose(exact, numeric, atol=1e-5 * scale)
    np.testing.assert_allclose(exact, exact.T, rtol=1e-14, atol=1e-14 * scale)


def test_hessian_of_a_pressed_pair_has_the_geometric_stiffness():
    """Two disks pressed along x: xx = S = 1.5 K sqrt(delta), zz = -F / d (analytic)."""
    radius = np.array([0.5, 0.5])
    delta = 0.01
    pos = np.array([[3.0, 20.0], [4.0 - delta, 20.0]])
    h = hessian(pos, radius, profile_of(Bottom()))
    kk = law().stiffness * np.sqrt(0.25)
    assert h[0, 0] == pytest.approx(1.5 * kk * np.sqrt(delta), rel=1e-9)
    assert h[1, 1] == pytest.approx(-kk * delta**1.5 / (1.0 - delta), rel=1e-9)
    assert h[0, 2] == pytest.approx(-h[0, 0], rel=1e-12)


def test_newton_puts_a_disk_to_rest_on_the_bottom():
    """From 10 % off the analytic overlap to 1e-12 in a few steps, exactly on the vertical."""
    r = 0.5
    radius = np.array([r])
    k_b = K_BOTTOM
    delta = (disk_mass(r) * G / (k_b * np.sqrt(r))) ** (2 / 3)
    pos = np.array([[2.0, r - 1.1 * delta]])
    state = grains(pos, radius)
    result = newton_polish(state, box(profile_of(Bottom())), law(k_bottom=k_b), SKIN, 1e-12, 20)
    assert result.converged and result.residual <= 1e-12 and result.iterations <= 8
    assert r - pos[0, 1] == pytest.approx(delta, rel=1e-10)
    assert pos[0, 0] == 2.0


def test_newton_settles_a_column():
    """A column of equal disks on the flat bottom: the pair below disk i carries (n - i) m g."""
    n, r = 5, 0.5
    radius = np.full(n, r)
    pos = np.array([[1.0, 0.998 * r + 0.998 * 2 * r * i] for i in range(n)])
    state = grains(pos, radius)
    result = newton_polish(
        state, box(profile_of(Bottom())), law(k_bottom=K_BOTTOM), SKIN, 1e-11, 30
    )
    assert result.converged
    m = disk_mass(r)
    kk = law().stiffness * np.sqrt(r / 2)
    for i in range(1, n):
        overlap = 2 * r - (pos[i, 1] - pos[i - 1, 1])
        assert overlap == pytest.approx(((n - i) * m * G / kk) ** (2 / 3), rel=1e-9)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_newton_finishes_what_fire_started(rng, name):
    """From FIRE's 1e-3, Newton reaches 1e-10 by the naive net forces, every profile."""
    profile = profile_of(PROFILES[name])
    pos, _, radius = gas(rng, 60, WIDTH, profile.max_height + 0.7, 14.0, 0.0)
    assert fire(pos, radius, profile, force_tol=1e-3).residual <= 1e-3
    result = newton_polish(grains(pos, radius), box(profile), law(), SKIN, 1e-10, 20)
    assert result.converged and result.iterations <= 10
    f = naive.forces(
        pos,
        np.zeros_like(pos),
        radius,
        disk_mass(radius),
        WIDTH,
        G,
        law().stiffness,
        0.0,
        naive_arcs(profile),
    )[0]
    assert np.max(np.hypot(*f.T) / (disk_mass(radius) * G)) <= 1.01e-10


def test_newton_stops_where_it_cannot_go_on():
    """A disk in free fall has no stiffness: nothing is solved, nothing moves, not converged."""
    pos = np.array([[2.0, 5.0]])
    result = newton_polish(
        grains(pos, np.array([0.5])), box(profile_of(Bottom())), law(), SKIN, 1e-9, 5
    )
    assert not result.converged and result.iterations == 0
    np.testing.assert_array_equal(pos, [[2.0, 5.0]])
