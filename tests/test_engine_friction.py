"""The frictional engine (issue #18) against a naive reference, analytic motions and invariants.

The law is issue #18's (LAMMPS ``gran/hertz/history``, docs/model.md#friction): a tangential
displacement xi per contact, f_s = -a (k_t xi + m_eff gamma_t v_t), a = sqrt(R_eff delta),
capped at mu f_n; torques -r f_t.  The kernels are called through ``engine_setup.py``; the
reference is ``naive.frictional_forces``, written from the spec.

One property of the law shapes the energy tests: f_s = -a(delta) k_t xi is not the gradient
of the spring energy U_t = a k_t |xi|^2 / 2 (that would need a normal force
-k_t |xi|^2 a'(delta) / 2, which the law does not have), so without damping and without
sliding E = kinetic (translation and rotation) + Hertz + U_t is not conserved: it changes by
W_a = int k_t |xi|^2 / 2 da, the work of the varying stiffness.  Sliding only dissipates, and
the projection of xi into the turning tangent removes (xi . n)^2 = O(|xi|^2 dtheta^2) of it
per step, which vanishes as dt -> 0.  The tests account for W_a step by step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import naive
from engine_setup import (
    K_BOTTOM,
    PROFILES,
    SKIN,
    WIDTH,
    forces,
    friction,
    frictional_forces_of,
    frictional_run,
    gas,
    grains,
    law,
    naive_arcs,
    naive_friction,
    naive_law,
    new_history,
    profile_of,
    run,
    spins,
)
from granstudy.engine import dynamics as dyn
from granstudy.engine.records import History
from granstudy.packing import disk_mass
from granstudy.params import Bottom, G

FLAT = profile_of(Bottom())
#: A flat bottom so wide that the pushed disk never crosses the seam (x needs no unwrapping).
LONG = profile_of(Bottom(), 200.0)


def copy_state(state, spin, history):
    """Independent copies of a (Grains, Spins, History) triple."""
    return (
        grains(state.pos.copy(), state.radius, state.vel.copy()),
        spins(spin.omega.copy(), state.radius, spin.inertia.copy(), spin.angle.copy()),
        History(history.partner.copy(), history.pair.copy(), history.bottom.copy()),
    )


def stored_pairs(history):
    """The History's pair displacements as {(i, j): xi} (the occupied slots only)."""
    i, s = np.nonzero(history.partner >= 0)
    return {(int(a), int(history.partner[a, b])): history.pair[a, b] for a, b in zip(i, s)}


def assert_same_history(h1, h2, rtol=0.0):
    p1, p2 = stored_pairs(h1), stored_pairs(h2)
    assert set(p1) == set(p2)
    for key, value in p1.items():
        np.testing.assert_allclose(value, p2[key], rtol=rtol, atol=rtol * 1e-3)
    np.testing.assert_allclose(h1.bottom, h2.bottom, rtol=rtol, atol=rtol * 1e-3)


# --- 1. forces, torques and displacements against the naive reference ---------------------


@pytest.mark.parametrize("update", [False, True])
@pytest.mark.parametrize("mu", [0.05, 0.5, 100.0])
@pytest.mark.parametrize("name", ["flat", "arcs"])
def test_frictional_forces_equal_naive(disks, rng, name, mu, update):
    """40 random overlapping disks with random velocities, spins and displacements.

    Every touching contact gets a displacement of up to 3 delta in a random direction
    (a normal part included, which the update projects away), so that |f_t| / f_n =
    ratio |xi| / delta spans (0, 0.93): mu = 0.05 slides at most contacts, mu = 0.5 at
    some, mu = 100 at none but those whose damped f_n is clipped to 0.  A third of the
    contacts start from xi = 0 (a new contact: without the update one that slides has no
    tangential force, and with it only the damping can make it slide), and listed pairs
    apart get a stale displacement, which the kernel must drop.  Damping, the bottom's own
    k, gamma and mu, and non-default ratios are all on, so that each constant is checked
    where it belongs.
    """
    profile = profile_of(PROFILES[name])
    n = 40
    pos, radius = disks(n, WIDTH, profile.min_height - 0.1, 6.0)
    vel = rng.normal(0.0, 1.0, pos.shape)
    omega = rng.normal(0.0, 2.0, n)
    contact_law = law(20.0, K_BOTTOM, 13.0)
    friction_law = friction(mu, 0.7 * mu, 0.31, 0.45)
    mass = disk_mass(radius)
    arcs = naive_arcs(profile)

    def naive_call(xi_pairs, xi_bottom, dt, update):
        return naive.frictional_forces(
            pos,
            vel,
            omega,
            radius,
            mass,
            WIDTH,
            G,
            naive_law(contact_law),
            naive_friction(friction_law),
            xi_pairs,
            xi_bottom,
            dt,
            update,
            arcs,
        )

    _, _, touching, bottom, _ = naive_call({}, {}, 0.0, False)

    def displacement(i, j=None):
        if rng.random() < 1 / 3:
            return np.zeros(2)
        if j is None:  # the bottom: the deepest overlap of the disk
            delta = max(c[1] for c in naive.bottom_contacts(pos[i, 0], pos[i, 1], radius[i], arcs))
        else:
            d = math.hypot(naive.min_image(pos[i, 0] - pos[j, 0], WIDTH), pos[i, 1] - pos[j, 1])
            delta = radius[i] + radius[j] - d
        angle = rng.uniform(0, 2 * math.pi)
        return rng.uniform(0, 3) * delta * np.array([math.cos(angle), math.sin(angle)])

    xi_pairs = {key: displacement(*key) for key in touching}
    xi_bottom = {key: displacement(key[0]) for key in bottom}
    apart = set(naive.pairs_within(pos, radius, WIDTH, SKIN)) - set(touching)
    assert apart, "the list should hold pairs apart"
    stale = {key: rng.normal(0.0, 0.01, 2) for key in apart}
    dt = 1e-3

    want_f, want_t, want_pairs, want_bottom, sliding = naive_call(xi_pairs, xi_bottom, dt, update)
    got_f, got_t, got_pairs, got_bottom, listed = frictional_forces_of(
        pos,
        vel,
        omega,
        radius,
        profile,
        contact_law,
        friction_law,
        xi_pairs | stale,
        xi_bottom,
        dt,
        update,
    )
    assert apart <= listed and len(touching) > 30 and len(bottom) > 1
    np.testing.assert_allclose(got_f, want_f, rtol=1e-12, atol=1e-12 * np.abs(want_f).max())
    np.testing.assert_allclose(got_t, want_t, rtol=1e-12, atol=1e-12 * np.abs(want_t).max())
    # the displacements after the call: the touching contacts' (the kernel keeps none apart)
    scale = max(np.abs(v).max() for v in want_pairs.values())
    assert set(got_pairs) == {key for key, value in want_pairs.items() if value.any()}
    for key, value in got_pairs.items():
        np.testing.assert_allclose(value, want_pairs[key], rtol=1e-12, atol=1e-12 * scale)
    assert set(got_bottom) == {key for key, value in want_bottom.items() if value.any()}
    for key, value in got_bottom.items():
        np.testing.assert_allclose(value, want_bottom[key], rtol=1e-12, atol=1e-12 * scale)
    # the configurations exercise what they are meant to
    fraction = len(sliding) / (len(touching) + len(bottom))
    assert {0.05: fraction > 0.5, 0.5: 0.1 < fraction < 0.5, 100.0: fraction < 0.1}[mu]
    assert np.abs(want_t).max() > 1.0


@pytest.mark.parametrize("name", ["flat", "arcs"])
def test_mu_zero_gives_the_frictionless_forces(disks, rng, name):
    """mu = 0 on pairs and bottom: compute_forces' forces to rounding, torques exactly zero.

    Whatever the displacements: with a zero Coulomb limit every tangential force is cut
    to zero.
    """
    profile = profile_of(PROFILES[name])
    n = 60
    pos, radius = disks(n, WIDTH, profile.min_height - 0.1, 8.0)
    vel = rng.normal(0.0, 1.0, pos.shape)
    omega = rng.normal(0.0, 2.0, n)
    touching = naive.pairs_within(pos, radius, WIDTH, 0.0)
    xi_pairs = {key: rng.normal(0.0, 0.01, 2) for key in touching}
    xi_bottom = {(i, 0): rng.normal(0.0, 0.01, 2) for i in range(n)}
    for update in (False, True):
        force, torque, *_ = frictional_forces_of(
            pos,
            vel,
            omega,
            radius,
            profile,
            law(20.0, K_BOTTOM, 13.0),
            friction(0.0),
            xi_pairs,
            xi_bottom,
            1e-3,
            update,
        )
        want = forces(
            pos, vel, radius, WIDTH, G, 20.0, profile, k_bottom=K_BOTTOM, gamma_bottom=13.0
        )[0]
        np.testing.assert_allclose(force, want, rtol=1e-13, atol=1e-13 * np.abs(want).max())
        assert np.all(torque == 0.0)


def test_mu_zero_dynamics_is_the_frictionless_dynamics(rng):
    """run_frictional_dynamics at mu = 0 follows run_dynamics (same fixed step) to rounding.

    60 colliding disks with damping, 3000 steps; the spins never move.  (The adaptive
    step would differ: the frictional stiffness bound includes the tangential springs.)
    """
    pos, vel, radius = gas(rng, 60, WIDTH, 0.6, 12.0, 1.0)
    state = grains(pos.copy(), radius, vel.copy())
    spin = spins(rng.normal(0.0, 1.0, 60), radius)
    omega0 = spin.omega.copy()
    frictional_run(
        state,
        spin,
        new_history(60, FLAT),
        steps=3000,
        dt=1e-4,
        contact_law=law(20.0),
        friction_law=friction(0.0),
    )
    status, *_ = run(pos, vel, radius, t_max=math.inf, gamma=20.0, fixed_dt=1e-4, max_steps=3000)
    assert status == dyn.OUT_OF_BUDGET
    np.testing.assert_allclose(state.pos, pos, rtol=0, atol=1e-11)
    np.testing.assert_allclose(state.vel, vel, rtol=0, atol=1e-9)
    assert np.array_equal(spin.omega, omega0)
    assert np.abs(vel).max() > 0.1  # the pile is still moving: a real comparison
