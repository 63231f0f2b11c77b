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
    HIGH,
    K_BOTTOM,
    KT_RATIO,
    PROFILES,
    SKIN,
    WIDTH,
    K,
    box,
    forces,
    friction,
    frictional_fire,
    frictional_forces_of,
    frictional_run,
    gas,
    grains,
    kernel_friction,
    law,
    naive_arcs,
    naive_friction,
    naive_law,
    new_history,
    profile_of,
    run,
    sphere_inertia,
    spins,
    step_rule,
)
from granstudy.engine import dynamics as dyn
from granstudy.engine.friction_contacts import frictional_contact_list
from granstudy.engine.friction_dynamics import run_frictional_dynamics
from granstudy.engine.neighbours import wrap_x
from granstudy.engine.records import History, StopRule, make
from granstudy.gas import initial_state
from granstudy.geometry import BottomProfile
from granstudy.packing import disk_mass, kernel_records
from granstudy.params import Bottom, G, Scenario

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

    Every touching contact gets a displacement of up to 3 delta: with the update in a
    random direction (a normal part included, which the update projects away), without
    it in the tangent plane (what every kernel stores: the 2D law works with the
    components along t, and a normal part would be ignored), so that |f_t| / f_n =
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

    def displacement(i, j=None, piece=None):
        if rng.random() < 1 / 3:
            return np.zeros(2)
        if j is None:  # the bottom, on its piece
            _, delta, nx, nz, _ = next(
                c
                for c in naive.bottom_contacts(pos[i, 0], pos[i, 1], radius[i], arcs)
                if c[0] == piece
            )
        else:
            dx = naive.min_image(pos[i, 0] - pos[j, 0], WIDTH)
            dz = pos[i, 1] - pos[j, 1]
            d = math.hypot(dx, dz)
            delta, nx, nz = radius[i] + radius[j] - d, dx / d, dz / d
        size = rng.uniform(0, 3) * delta
        if not update:  # what the kernels store: a displacement in the tangent plane
            return size * rng.choice([-1.0, 1.0]) * np.array([-nz, nx])
        angle = rng.uniform(0, 2 * math.pi)
        return size * np.array([math.cos(angle), math.sin(angle)])

    xi_pairs = {key: displacement(*key) for key in touching}
    xi_bottom = {key: displacement(key[0], piece=key[1]) for key in bottom}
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


# --- 2. analytic motions ---------------------------------------------------------------------

R_DISK, MU = 0.5, 0.5
M_DISK = disk_mass(R_DISK)
#: The disk on the bottom: its own k (K_BOTTOM), the tangential spring a k_t of it.
DELTA_REST = (M_DISK * G / (K_BOTTOM * math.sqrt(R_DISK))) ** (2 / 3)
SPRING = math.sqrt(R_DISK * DELTA_REST) * KT_RATIO * K_BOTTOM
#: A strong bottom damping, gamma = gamma_t = 400, damps the spring's oscillation (at the
#: rate a gamma_t / 2 = 2.9 with the rotation frozen) in a few time units.
PUSH_LAW = {"k_bottom": K_BOTTOM, "gamma_bottom": 400.0}
PUSH_FRICTION = {"damping_ratio": 1.0}


def pushed_disk(push, frozen, chunks, chunk_steps, dt=1e-3):
    """A disk at rest on the flat bottom, pushed along x by ``push``; runs ``chunks`` runs.

    Returns the state after each run: rows (t, x, vx, omega, angle, xi_x, xi_z).
    """
    pos = np.array([[3.0, R_DISK - DELTA_REST]])
    state = grains(pos, np.array([R_DISK]), np.zeros((1, 2)))
    spin = spins(np.zeros(1), np.array([R_DISK]), np.inf if frozen else None)
    history = new_history(1, FLAT)
    rows, t = [(0.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0)], 0.0
    for _ in range(chunks):
        result = frictional_run(
            state,
            spin,
            history,
            steps=chunk_steps,
            dt=dt,
            contact_law=law(0.0, **PUSH_LAW),
            friction_law=friction(MU, **PUSH_FRICTION),
            push=np.array([[push, 0.0]]),
            profile=LONG,
        )
        t += result.time
        rows.append(
            (
                t,
                state.pos[0, 0],
                state.vel[0, 0],
                spin.omega[0],
                spin.angle[0],
                *history.bottom[0, 0],
            )
        )
        assert abs(state.vel[0, 1]) < 1e-12  # the friction has no normal part on the flat bottom
    return np.array(rows)


@pytest.mark.parametrize("load", [0.4, 0.8, 1.5])
def test_pushed_disk_without_rotation_sticks_then_slides(load):
    """Rotation frozen (I = inf), push F = load mu m g along x, applied at t = 0.

    Below mu m g the disk ends at rest where the tangential force balances the push,
    a k_t xi = F.  On the way the spring overshoots (undamped, to 2 F): below mu m g / 2
    it never slips, the disk moves only by the spring's stretch, xi = x - x0 (both grow
    by the same v dt), bounded by 2 F / (a k_t); at 0.8 it slips during the overshoot
    (x - x0 > xi) and then sticks.  Above mu m g it slides with the acceleration
    (F - mu m g) / m.
    """
    push = load * MU * M_DISK * G
    rows = pushed_disk(push, True, 20, 500)
    t, x, vx, omega, _, xi_x, xi_z = rows.T
    assert np.all(omega == 0.0) and np.all(xi_z == 0.0)
    if load < 1:
        assert SPRING * xi_x[-1] == pytest.approx(push, rel=1e-8)
        assert abs(vx[-1]) < 1e-9
        assert SPRING * np.abs(xi_x).max() < MU * M_DISK * G  # Coulomb's limit never passed
    if load < 0.5:
        np.testing.assert_allclose(xi_x, x - 3.0, rtol=0, atol=1e-12)
        assert np.all(np.abs(xi_x) <= 2 * push / SPRING)
    elif load < 1:
        assert x[-1] - 3.0 > 1.5 * xi_x[-1]  # the slip of the overshoot
        np.testing.assert_allclose(np.diff(x[-5:]), 0.0, atol=1e-11)  # stuck since
    else:
        acceleration = np.diff(vx[2:]) / np.diff(t[2:])
        np.testing.assert_allclose(acceleration, (push - MU * M_DISK * G) / M_DISK, rtol=1e-9)


@pytest.mark.parametrize("load", [0.4, 0.95, 1.5])
def test_pushed_disk_rolls_then_slips(load):
    """Rotation free (I = 2/5 m r^2), push F = load 3.5 mu m g at the centre.

    Rolling without slipping: m a = F - f, I a / r = f r, so a = F / (1.4 m), the friction
    f = (2/7) F and r omega = -v; it needs f <= mu m g, F <= 3.5 mu m g.  Above, the disk
    slips: a = (F - mu m g) / m and d omega / dt = -mu m g r / I.  The kinematics of the
    spring: xi grows by (v + r omega) dt, so xi = (x - x0) + r (angle - angle0) as long as
    the contact never slipped (below half the limit, where the spring's overshoot stays
    under it; at 0.95 it slips at the start and then rolls).
    """
    push = load * 3.5 * MU * M_DISK * G
    inertia = sphere_inertia(R_DISK)
    rows = pushed_disk(push, False, 10, 1000)
    t, x, vx, omega, angle, xi_x, xi_z = rows.T
    assert np.all(xi_z == 0.0)
    late = slice(5, None)  # the spring's oscillation has died out (e^-20 by t = 5)
    acceleration = np.diff(vx[late]) / np.diff(t[late])
    spin_up = np.diff(omega[late]) / np.diff(t[late])
    if load < 1:
        np.testing.assert_allclose(acceleration, push / (1.4 * M_DISK), rtol=1e-9)
        np.testing.assert_allclose(spin_up, -push / (1.4 * M_DISK * R_DISK), rtol=1e-9)
        np.testing.assert_allclose(R_DISK * omega[late], -vx[late], rtol=1e-10)
        np.testing.assert_allclose(SPRING * xi_x[late], 2 / 7 * push, rtol=1e-9)
        slip = x - 3.0 + R_DISK * angle - xi_x
        if load < 0.5:
            np.testing.assert_allclose(slip, 0.0, rtol=0, atol=1e-11)
        else:
            assert slip[-1] > xi_x[-1]  # slipped at the start
            np.testing.assert_allclose(np.diff(slip[late]), 0.0, atol=1e-11)  # rolls since
    else:
        np.testing.assert_allclose(acceleration, (push - MU * M_DISK * G) / M_DISK, rtol=1e-9)
        np.testing.assert_allclose(spin_up, -MU * M_DISK * G * R_DISK / inertia, rtol=1e-9)
        assert vx[-1] + R_DISK * omega[-1] > 1.0  # slipping, faster and faster


def oblique(r0, r1, vn, vt, angle, gap=0.02):
    """Two disks without spin, ``gap / vn`` before touching along n = (cos, sin) angle.

    The relative velocity v0 - v1 = -vn n + vt t, zero momentum.  Returns (state,
    spins, history, n, t).
    """
    radius = np.array([r0, r1])
    mass = disk_mass(radius)
    n = np.array([math.cos(angle), math.sin(angle)])
    t = np.array([-n[1], n[0]])
    relative = -vn * n + vt * t
    p1 = np.array([5.0, HIGH])
    pos = np.array([p1 + (r0 + r1) * n - gap / vn * relative, p1])
    vel = np.array([mass[1] / mass.sum() * relative, -mass[0] / mass.sum() * relative])
    state = grains(pos, radius, vel)
    return state, spins(np.zeros(2), radius), new_history(2, FLAT), n, t


def kinetic(state, spin):
    """Translational plus rotational kinetic energy (m0 g d)."""
    return float(
        0.5 * state.mass @ np.sum(state.vel**2, axis=1) + 0.5 * spin.inertia @ spin.omega**2
    )


def test_sliding_oblique_collision_impulses():
    """mu = 0.01, no gravity, no damping: the contact slides from its first step to its last.

    Then f_t = -mu f_n at every step, so the tangential impulse is J_t = mu J_n, and both
    disks spin up by the same torque impulse r J_t: I_i omega_i = r_i mu J_n.  J_n follows
    from the momentum change, |dp_0| = sqrt(1 + mu^2) J_n up to the turn of the line of
    centres during the contact (theta ~ vt t_c / (r0 + r1) ~ 0.01: 1e-5 relative), and is
    Hertz's 2 m_eff vn up to the centrifugal term vt^2 / (r0 + r1) of the turning line of
    centres (2e-3 here).  The slip speed falls linearly with the tangential impulse,
    s = vt - J_t (1 / m_eff + r0^2 / I0 + r1^2 / I1), and stays positive; the friction
    dissipates J_t (s_0 + s_1) / 2, up to the normal velocity turned into the tangent by
    the line's turn (theta vn / vt ~ 4 %: measured 1.3 %).
    """
    mu, vn, vt, (r0, r1) = 0.01, 1.0, 0.3, (0.4, 0.6)
    state, spin, history, n, t = oblique(r0, r1, vn, vt, 0.7)
    mass, inertia = state.mass, spin.inertia
    meff = mass.prod() / mass.sum()
    e0, vel0 = kinetic(state, spin), state.vel.copy()
    frictional_run(state, spin, history, steps=8000, dt=1e-5, friction_law=friction(mu), g=0.0)
    assert np.all(history.partner == -1), "the contact has opened"
    dp0 = mass[0] * (state.vel[0] - vel0[0])
    np.testing.assert_allclose(mass @ state.vel, 0.0, atol=1e-14)
    impulse = inertia * spin.omega / state.radius  # r_i J_t = I_i omega_i
    assert impulse[0] == pytest.approx(impulse[1], rel=1e-12)
    normal = np.linalg.norm(dp0) / math.sqrt(1 + mu * mu)
    assert impulse[0] == pytest.approx(mu * normal, rel=1e-4)
    assert normal == pytest.approx(2 * meff * vn, rel=3e-3)
    np.testing.assert_allclose(spin.omega, 2 * mu * meff * vn * state.radius / inertia, rtol=3e-3)
    slip_after = vt - impulse[0] * (1 / meff + (state.radius**2 / inertia).sum())
    assert slip_after > 0.5 * vt
    assert e0 - kinetic(state, spin) == pytest.approx(impulse[0] * (vt + slip_after) / 2, rel=3e-2)


def pair_spring(state, history, constants):
    """(Hertz energy, a, |xi|^2) of the pair (0, 1) (zeros when apart)."""
    k, kt = constants
    d = state.pos[0] - state.pos[1]
    d[0] = naive.min_image(d[0], WIDTH)
    delta = state.radius.sum() - math.hypot(*d)
    if delta <= 0:
        return 0.0, 0.0, 0.0
    reff = state.radius.prod() / state.radius.sum()
    xi = stored_pairs(history).get((0, 1), np.zeros(2))
    return 0.4 * k * math.sqrt(reff) * delta**2.5, math.sqrt(reff * delta), float(xi @ xi)


@pytest.mark.parametrize("vt", [0.3, 1.0])
def test_sticking_collision_energy(vt):
    """mu = 100, no damping: E changes through the collision by W_a alone (module doc).

    E = kinetic (with rotation) + Hertz + a k_t |xi|^2 / 2, followed one step at a time
    (a run of one step per call: test_two_runs_equal_one_run shows that this is the
    same trajectory, bit for bit); W_a = sum k_t |xi|^2 / 2 da by the trapezoid rule.
    Measured: E loses 1.4e-4 (vt = 0.3) and 2.2e-3 (vt = 1) of itself, W_a accounts for
    all but 4e-8 and 2.5e-7 of it (within 2e-7 and 7e-7 at every step), a rest that
    shrinks with dt (the projection's O(dtheta^2) per step, Verlet's O(dt^2), and the
    steps where the contact slides as f_n -> 0 at its end).
    """
    dt = 1e-5
    state, spin, history, _, _ = oblique(0.4, 0.6, 1.0, vt, 0.7)
    constants = (K, KT_RATIO * K)
    e0 = kinetic(state, spin)
    work, previous = 0.0, (0.0, 0.0)
    drift = []
    for _ in range(8000):
        frictional_run(state, spin, history, steps=1, dt=dt, friction_law=friction(100.0), g=0.0)
        hertz, a, xi2 = pair_spring(state, history, constants)
        work += 0.5 * constants[1] * 0.5 * (xi2 + previous[1]) * (a - previous[0])
        previous = (a, xi2)
        drift.append(kinetic(state, spin) + hertz + 0.5 * a * constants[1] * xi2 - e0 - work)
    assert np.all(history.partner == -1), "the collision is over"
    loss = e0 - kinetic(state, spin)
    assert loss > 1e-4 * e0  # not conserved ...
    assert abs(loss + work) < 2e-6 * e0  # ... by W_a
    assert np.abs(drift).max() < 2e-6 * e0  # at every step
    assert np.all(spin.omega > 0)  # the spins were driven (the rolling contact turned both)


# --- 3. energy of a pile without damping ------------------------------------------------------


def pile_springs(state, history, contact_law):
    """Energy (kinetic, gravity, Hertz, springs) of disks on the flat bottom, and the springs.

    Returns (E without kinetic, a (N, N + 1), |xi|^2 (N, N + 1)): column N is the bottom.
    """
    pos, radius, mass = state.pos, state.radius, state.mass
    n = len(radius)
    k, kb = contact_law.stiffness, contact_law.bottom_stiffness
    i, j = np.triu_indices(n, 1)
    dx = pos[i, 0] - pos[j, 0]
    dx -= WIDTH * np.round(dx / WIDTH)
    delta = radius[i] + radius[j] - np.hypot(dx, pos[i, 1] - pos[j, 1])
    reff = radius[i] * radius[j] / (radius[i] + radius[j])
    touch = delta > 0
    a = np.zeros((n, n + 1))
    a[i[touch], j[touch]] = np.sqrt(reff[touch] * delta[touch])
    energy = float(mass @ pos[:, 1]) * G + 0.4 * k * float(
        np.sum(np.sqrt(reff[touch]) * delta[touch] ** 2.5)
    )
    bottom = radius - pos[:, 1]
    on = bottom > 0
    a[on, n] = np.sqrt(radius[on] * bottom[on])
    energy += 0.4 * kb * float(np.sum(np.sqrt(radius[on]) * bottom[on] ** 2.5))
    xi2 = np.zeros((n, n + 1))
    for (p, q), xi in stored_pairs(history).items():
        xi2[p, q] = xi @ xi
    xi2[:, n] = np.sum(history.bottom[:, 0] ** 2, axis=1)
    kt = np.full(n + 1, KT_RATIO * k)
    kt[n] = KT_RATIO * kb
    assert np.all(a[xi2 > 0] > 0), "a stored displacement belongs to a touching contact"
    return energy + 0.5 * float(np.sum(kt * a * xi2)), a, xi2, kt


@pytest.mark.parametrize("mu", [100.0, 0.5])
def test_pile_energy_without_damping(rng, mu):
    """30 disks colliding in a loose pile on the flat bottom, no damping, 2000 steps of 1e-4.

    E - W_a (module doc) never rises by more than 1e-5 of the kinetic energy (as the
    frictionless test_energy_conserved_without_damping allows; measured: 2e-8 at mu = 100,
    and at mu = 0.5 it only falls): the rest is
    velocity Verlet's bounded error, O((dt / t_c)^2) of the energy in the contacts, and
    sliding (at mu = 0.5, and at mu = 100 in the last steps of every contact that opens,
    where mu f_n -> 0 faster than a k_t xi) only dissipates.  E itself is not conserved:
    W_a is 3e-3 (mu = 100) and 6e-2 (mu = 0.5) of the kinetic energy.
    """
    pos, vel, radius = gas(rng, 30, WIDTH, 0.6, 6.0, 0.2)
    state = grains(pos, radius, vel)
    spin = spins(rng.normal(0.0, 1.0, 30), radius)
    history = new_history(30, FLAT)
    contact_law = law(0.0, K_BOTTOM)
    # 6 time units with damping first: a pile with lasting contacts
    frictional_run(
        state,
        spin,
        history,
        steps=15000,
        dt=4e-4,
        contact_law=law(20.0, K_BOTTOM),
        friction_law=friction(mu),
    )
    potential, a_old, xi2_old, kt = pile_springs(state, history, contact_law)
    e0, ke0 = potential + kinetic(state, spin), kinetic(state, spin)
    assert np.count_nonzero(a_old) > 10
    work, budget = 0.0, []
    for _ in range(2000):
        frictional_run(
            state,
            spin,
            history,
            steps=1,
            dt=1e-4,
            contact_law=contact_law,
            friction_law=friction(mu),
        )
        potential, a, xi2, _ = pile_springs(state, history, contact_law)
        work += 0.25 * float(np.sum(kt * (xi2 + xi2_old) * (a - a_old)))
        a_old, xi2_old = a, xi2
        budget.append(potential + kinetic(state, spin) - e0 - work)
    assert np.max(budget) < 1e-5 * ke0
    assert abs(work) > 1e-3 * ke0  # W_a is no rounding
    if mu < 1:
        assert budget[-1] < -1e-3 * ke0  # sliding dissipated


# --- 4. the history: across list builds, dropped at an opening, kept between runs ----------


@pytest.fixture(scope="module")
def moving_pile():
    """30 disks a while after their fall, still moving, with lasting contacts: (state, spins,
    history) after 4 time units of damped frictional dynamics (mu = 0.5)."""
    rng = np.random.default_rng(7)
    pos, vel, radius = gas(rng, 30, WIDTH, 0.6, 6.0, 0.5)
    state = grains(pos, radius, vel)
    spin = spins(rng.normal(0.0, 1.0, 30), radius)
    history = new_history(30, FLAT)
    frictional_run(
        state,
        spin,
        history,
        steps=10000,
        dt=4e-4,
        contact_law=law(20.0, K_BOTTOM),
        friction_law=friction(0.5),
    )
    assert (
        len(stored_pairs(history)) >= 10 and np.abs(state.vel).max() > 0.05 and history.bottom.any()
    )
    return state, spin, history


def assert_same_run(a, b, rtol=0.0):
    """Two (state, spins, history) triples equal: bit for bit (rtol = 0) or to rtol."""
    for x, y in [(a[0].pos, b[0].pos), (a[0].vel, b[0].vel), (a[1].omega, b[1].omega)]:
        np.testing.assert_allclose(x, y, rtol=rtol, atol=rtol * np.abs(x).max())
    np.testing.assert_allclose(a[1].angle, b[1].angle, rtol=rtol, atol=rtol)
    assert_same_history(a[2], b[2], rtol)


def test_history_is_carried_across_list_builds(moving_pile):
    """Skins 0.1 and 0.5: the lists are built at other times (the contacts' displacements
    go through the History at every build), the trajectory is the same.

    Measured: bit for bit (the pair list's order of the touching pairs does not depend on
    the skin here); asked: 1e-12.  A history dropped or mixed up at a build would change
    the tangential forces by O(1).
    """
    runs = []
    for skin in (0.1, 0.5):
        copy = copy_state(*moving_pile)
        result = frictional_run(
            *copy,
            steps=3000,
            dt=1e-4,
            contact_law=law(20.0, K_BOTTOM),
            friction_law=friction(0.5),
            skin=skin,
        )
        runs.append((copy, result.rebuilds))
    assert runs[0][1] > runs[1][1] + 3
    assert_same_run(runs[0][0], runs[1][0], rtol=1e-12)
    assert len(stored_pairs(runs[0][0][2])) >= 5


def test_history_is_dropped_when_a_contact_opens():
    """A spinning disk bounces on the flat bottom (gravity, no damping, mu = 0.3).

    While it touches, its xi grows (and is cut at the Coulomb limit); the step it leaves,
    the History's xi is zero, and stays so in flight; at the first step of the next
    landing xi is this step's growth alone, g = (v_x + r omega) dt (in flight v_x and
    omega do not change, so the step's velocities are the ones before it), cut at the
    Coulomb limit of the new contact's small overlap: |a k_t xi| <= mu f_n, |xi| <=
    mu delta / ratio.  An old xi kept would show in the sign or the size.
    """
    r = 0.5
    state = grains(np.array([[3.0, r + 0.05]]), np.array([r]), np.array([[0.4, -1.0]]))
    spin = spins(np.array([2.0]), np.array([r]))
    history = new_history(1, FLAT)
    dt = 1e-4

    def step(steps=1):
        vx, omega = state.vel[0, 0], spin.omega[0]
        frictional_run(
            state,
            spin,
            history,
            steps=steps,
            dt=dt,
            contact_law=law(0.0, K_BOTTOM),
            friction_law=friction(0.3),
        )
        return (vx + r * omega) * dt

    for landing in range(2):
        steps = 0
        while not history.bottom.any():  # fall until the contact begins
            growth = step()
            steps += 1
            assert steps < 1000
        xi_first = history.bottom[0, 0].copy()
        if landing == 1:
            cap = 0.3 * (r - state.pos[0, 1]) / KT_RATIO
            want = math.copysign(min(abs(growth), cap), growth)
            assert xi_first[0] == pytest.approx(want, rel=1e-12) and xi_first[1] == 0.0
        largest, steps = 0.0, 0
        while history.bottom.any():  # the contact lasts (a few hundred steps)
            largest = max(largest, abs(history.bottom[0, 0, 0]))
            step()
            steps += 1
            assert steps < 3000, "the History keeps a displacement after the contact"
        assert state.pos[0, 1] > r and state.vel[0, 1] > 0  # it has left the bottom
        for _ in range(100):  # in flight
            step()
            assert np.all(history.bottom == 0.0)
        assert largest > 50 * abs(xi_first[0])  # the first contact's xi was no small thing
        if landing == 0:  # most of the flight in one run, to 0.05 before the landing
            step(int((2 * state.vel[0, 1] / G - 0.05) / dt))
            assert np.all(history.bottom == 0.0) and state.pos[0, 1] > r


def test_bottom_history_follows_a_contact_across_a_smooth_join():
    """A disk rolls down the hill of the study's profile into the valley, in contact all along.

    The join of the convex and the concave arc at x = W/2 is smooth (the slope is
    continuous, docs/model.md), and a disk rolling across it (no slip needed:
    tan(theta) = 0.63 < 3.5 mu) never leaves the bottom (v^2 / (R + r) = 0.3 g <
    g cos(theta) = 0.78 g).  Its contact lasts, so its tangential displacement, which
    carries the rolling disk's static friction (2/7) m g sin(theta), must go on from
    where it was; only a contact that opens drops it (issue #18: "kept while the contact
    lasts").  The Hertz law's R_eff changes at the join (the normal force and a jump by
    sqrt((R + r) / (R - r)) = 1.13), xi itself need not.  Measured: |xi| falls from
    2.3e-4 to 9.5e-7 in the step the contact point crosses the join, and turns round.
    """
    profile = profile_of(PROFILES["arcs"])
    big_r, r = 4.0, 0.5
    theta = 0.45  # from the hilltop; the join is at sin(theta) = (W / 4) / R = 0.625
    normal = np.array([math.sin(theta), math.cos(theta)])
    pos = np.array([[profile.cx[0], profile.cz[0]]]) + (big_r + r - 1e-3) * normal
    state = grains(pos, np.array([r]), np.zeros((1, 2)))
    spin = spins(np.zeros(1), np.array([r]))
    history = new_history(1, profile)
    rules = {
        "dt": 1e-4,
        "profile": profile,
        "contact_law": law(0.0, K_BOTTOM, 20.0),
        "friction_law": friction(0.5),
    }
    for _ in range(400):  # in runs of 100 steps to the run in which the join is crossed
        before = copy_state(state, spin, history)
        frictional_run(state, spin, history, steps=100, **rules)
        if history.bottom[0, 1].any():
            break
    state, spin, history = before
    assert history.bottom[0, 0].any() and not history.bottom[0, 1].any()
    xi = [history.bottom[0].sum(axis=0).copy()]
    while not history.bottom[0, 1].any():
        frictional_run(state, spin, history, steps=1, **rules)
        assert history.bottom[0].any(), "the contact never opens"
        xi.append(history.bottom[0].sum(axis=0).copy())
    # it rolls: the surfaces' relative velocity at the contact (module doc) nearly vanishes
    n = state.pos[0] - (profile.cx[0], profile.cz[0])
    n /= np.linalg.norm(n)
    v = state.vel[0]
    slip = v - (v @ n) * n - r * spin.omega[0] * np.array([-n[1], n[0]])
    assert np.linalg.norm(slip) < 0.05 * np.linalg.norm(v) and np.linalg.norm(v) > 0.5
    before, after = np.linalg.norm(xi[-2]), np.linalg.norm(xi[-1])
    assert before > 1e-4
    assert after == pytest.approx(before, rel=0.25)


@pytest.mark.parametrize("gamma", [0.0, 20.0])
def test_two_runs_equal_one_run(moving_pile, gamma):
    """A run of 2M steps against two runs of M: bit for bit without damping.

    Each run starts with a force evaluation of the state it is given, without growing
    xi; without damping that gives the forces of the last step of the run before (the
    same xi, as the History keeps it), at sliding contacts too (checked: some slide),
    and the lists rebuilt at the start change no sum here.  With damping it is not bit
    for bit: the restart's evaluation damps with the full-step velocities where a
    continuing run kicks with the forces of the half-step ones (as a new ``run`` of
    LAMMPS does): a difference O(gamma dt) in one kick, 1e-6 here.
    """
    m = 1000
    contact_law, friction_law = law(gamma, K_BOTTOM), friction(0.5)
    one, two = copy_state(*moving_pile), copy_state(*moving_pile)
    frictional_run(*one, steps=2 * m, dt=1e-4, contact_law=contact_law, friction_law=friction_law)
    for _ in range(2):
        frictional_run(*two, steps=m, dt=1e-4, contact_law=contact_law, friction_law=friction_law)
    if gamma == 0.0:
        assert_same_run(one, two)
        state = one[0]
        wrap_x(state.pos, WIDTH)
        record = kernel_friction(friction_law, contact_law)
        contacts = frictional_contact_list(state, box(FLAT), contact_law, record, one[2])
        assert contacts.sliding.any() and not contacts.sliding.all()
    else:
        assert_same_run(one, two, rtol=1e-4)
        assert not np.array_equal(one[0].vel, two[0].vel)


# --- 5. determinism ------------------------------------------------------------------------


def settle_and_quench(scenario, seed, friction_law):
    """The protocol's two stages with the frictional kernels: damped dynamics with the
    adaptive step until settled, then FIRE to force_tol.  Returns (records, results)."""
    proto = scenario.protocol
    state = initial_state(scenario, seed)
    profile = BottomProfile.from_bottom(scenario.bottom, scenario.width)
    state_, container, contact_law = kernel_records(scenario, state, profile)
    n = scenario.n_particles
    spin = spins(np.zeros(n), state.radius)
    history = new_history(n, profile)
    stop = make(
        StopRule,
        t_min=proto.settle_min_time,
        t_max=proto.settle_max_time,
        ke_tol=proto.settle_kinetic_energy,
        force_tol=0.0,
        check_every=50,
        overlap_limit=proto.max_overlap_fraction * float(state.radius.min()),
        floor_z=profile.min_height - scenario.largest_radius,
        max_steps=2**62,
    )
    settled = run_frictional_dynamics(
        state_,
        spin,
        container,
        contact_law,
        kernel_friction(friction_law, contact_law),
        history,
        np.zeros((n, 2)),
        proto.skin,
        step_rule(0.0, proto.dt_max, proto.steps_per_period, proto.steps_per_collision),
        stop,
    )
    quenched = frictional_fire(
        state_,
        spin,
        container,
        contact_law,
        friction_law,
        history,
        dt_start=settled.last_dt,
        force_tol=proto.force_tol,
        skin=proto.skin,
    )
    wrap_x(state_.pos, scenario.width)
    return (state_, spin, history, container, contact_law, profile), (settled, quenched)


SMALL_PILE = {"n_particles": 120, "width": 8.0}


def test_frictional_kernels_are_deterministic():
    """The same inputs, twice: the same bits out of run_frictional_dynamics (adaptive step)
    and run_frictional_fire, and the same results."""
    scenario = Scenario("friction", **SMALL_PILE, bottom=Bottom("arcs", arc_radius=4.0))
    friction_law = friction(0.5, 0.3)
    (a, ra), (b, rb) = (settle_and_quench(scenario, 4, friction_law) for _ in range(2))
    for x, y in zip(ra, rb):
        np.testing.assert_equal(tuple(x), tuple(y))  # (nan == nan here)
    assert_same_run(a[:3], b[:3])
    assert ra[0].status == dyn.DONE and ra[1].status == dyn.DONE


# --- 6. a static frictional packing --------------------------------------------------------


@pytest.mark.parametrize("bottom", [Bottom(), Bottom("arcs", arc_radius=4.0)], ids=["flat", "arcs"])
def test_quenched_pile_is_static_and_obeys_coulomb(bottom):
    """120 disks settled and relaxed with friction (mu = 0.5, bottom mu = 0.3).

    FIRE stops at force and torque residuals <= 1e-9 (m g, m g d).  From the frictional
    contact list alone: the net force and torque of every disk (sum fn n + ft t, torques
    -r ft on both disks, gravity) vanish to the same 1e-9; fn is Hertz of the overlap; the
    total force is fn n + ft t with n from the positions; |ft| <= mu fn (the bottom's mu
    at the bottom) to rounding; ft = -a k_t xi where the contact sticks; the sliding flag
    is |ft| at the limit.  The naive reference, given the History, finds the same
    residuals.
    """
    mu, bottom_mu = 0.5, 0.3
    scenario = Scenario("friction", **SMALL_PILE, bottom=bottom)
    friction_law = friction(mu, bottom_mu)
    (state, spin, history, container, contact_law, profile), (_, quenched) = settle_and_quench(
        scenario, 3, friction_law
    )
    assert quenched.status == dyn.DONE and quenched.residual <= 1e-9
    pos, radius, mass = state.pos, state.radius, state.mass
    n = len(radius)
    c = frictional_contact_list(
        state, container, contact_law, kernel_friction(friction_law, contact_law), history
    )
    pair, ground = c.b >= 0, c.b < 0
    assert ground.sum() >= 5 and pair.sum() > n

    # the net force and torque of every disk, by hand from the list
    force = np.zeros((n, 2))
    force[:, 1] = -mass * G
    torque = np.zeros(n)
    np.add.at(force, c.a, np.stack([c.fx, c.fz], axis=1))
    np.add.at(force, c.b[pair], -np.stack([c.fx[pair], c.fz[pair]], axis=1))
    np.add.at(torque, c.a, -radius[c.a] * c.ft)
    np.add.at(torque, c.b[pair], -radius[c.b[pair]] * c.ft[pair])
    residual = max(np.max(np.hypot(*force.T) / (mass * G)), np.max(np.abs(torque) / (mass * G)))
    assert residual <= 1e-9 + 1e-12
    assert residual == pytest.approx(quenched.residual, rel=1e-3)
    assert np.max(np.abs(torque) / (mass * G)) > 1e-13  # the torques are there to balance

    # every contact from the positions: n, Hertz, Coulomb, the spring
    arcs = naive_arcs(profile)
    k_t = np.where(pair, KT_RATIO * contact_law.stiffness, KT_RATIO * contact_law.bottom_stiffness)
    limit = np.where(pair, mu, bottom_mu) * c.fn
    normal = np.zeros((len(c.a), 2))
    reff = np.zeros(len(c.a))
    for m_, (a, b, arc) in enumerate(zip(c.a, c.b, c.arc)):
        if b >= 0:
            dx = naive.min_image(pos[a, 0] - pos[b, 0], scenario.width)
            d = np.array([dx, pos[a, 1] - pos[b, 1]])
            normal[m_] = d / np.linalg.norm(d)
            reff[m_] = radius[a] * radius[b] / (radius[a] + radius[b])
            assert c.overlap[m_] == pytest.approx(radius[a] + radius[b] - np.linalg.norm(d))
        else:
            (found,) = [x for x in naive.bottom_contacts(*pos[a], radius[a], arcs) if x[0] == arc]
            normal[m_] = found[2:4]
            reff[m_] = found[4]
            assert c.overlap[m_] == pytest.approx(found[1], rel=1e-12)
    k = np.where(pair, contact_law.stiffness, contact_law.bottom_stiffness)
    np.testing.assert_allclose(c.fn, k * np.sqrt(reff) * c.overlap**1.5, rtol=1e-12)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    total = c.fn[:, None] * normal + c.ft[:, None] * tangent
    np.testing.assert_allclose(
        np.stack([c.fx, c.fz], axis=1), total, rtol=0, atol=1e-12 * c.fn.max()
    )
    assert np.all(np.abs(c.ft) <= limit * (1 + 1e-12))
    np.testing.assert_array_equal(c.sliding, np.abs(c.ft) >= (1 - 1e-6) * limit)
    stick = ~c.sliding
    spring = -np.sqrt(reff * c.overlap) * k_t * c.xi
    np.testing.assert_allclose(c.ft[stick], spring[stick], rtol=1e-10, atol=1e-14)
    assert np.max(np.abs(c.ft) / limit) > 0.5  # friction is mobilised somewhere
    assert np.all(np.abs(c.ft[ground]) <= bottom_mu * c.fn[ground] * (1 + 1e-12))

    # the naive reference from the History
    xi_bottom = {
        (i, p): history.bottom[i, p]
        for i in range(n)
        for p in range(history.bottom.shape[1])
        if history.bottom[i, p].any()
    }
    naive_force, naive_torque, *_ = naive.frictional_forces(
        pos,
        np.zeros((n, 2)),
        np.zeros(n),
        radius,
        mass,
        scenario.width,
        G,
        naive_law(contact_law),  # (at rest: no damping acts)
        naive_friction(friction_law),
        stored_pairs(history),
        xi_bottom,
        0.0,
        False,
        arcs,
    )
    # an overlap is a small difference of O(1) numbers, and the naive arcs are built on
    # their own (their centres differ from the kernel's in the last bits): an ulp of
    # overlap moves a force by the contact stiffness (~3e3 m g / d) times 2e-16 d
    np.testing.assert_allclose(naive_force, force, rtol=0, atol=1e-11)
    np.testing.assert_allclose(naive_torque, torque, rtol=0, atol=1e-11)
