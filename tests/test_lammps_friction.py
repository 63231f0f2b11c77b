"""LAMMPS's frictional law (gran/hertz/history, wall/gran) alone, against analytic physics.

Issue 18, item 6: before granstudy's frictional engine is compared with LAMMPS, the
LAMMPS side is checked on cases whose answers are known.  The study's units (d = 1,
m0 = 1, g = 1), a disk of radius 0.5 and mass 1 on the flat bottom, k of the study's
material, the bottom 2k (``Bottom().stiffness_ratio``), mu = 0.5, gamma_n = 0 (the
normal damping laws of the two codes differ) and a tangential damping gamma_t > 0 so
that the tangential spring's transients decay within a stair of the push.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from granstudy import lammps
from granstudy import lammps_friction as lf
from granstudy.gas import initial_state
from granstudy.params import Bottom, Material, Scenario

pytestmark = pytest.mark.skipif(
    lammps.lmp_executable() is None,
    reason="LAMMPS (lmp) is not on the PATH: apt-get install lammps",
)

K = Material().stiffness
K_BOTTOM = Bottom().stiffness_ratio * K
MU = 0.5
RADIUS = 0.5
DT = 5e-4
#: Steps per chunk of the disk runs (0.25 time units).
M = 500
#: Tangential damping (1 / sqrt(d/g)): the disk's tangential spring a k_t is then
#: damped at 0.4 (frozen: decay rate 9 / time) and 0.8 (rolling: 31 / time) of
#: critical, so that its transients are below 1e-9 after 2 and 1 time units.
GAMMA_T = 1000.0


def _disk_on_bottom(tmp_path, levels: np.ndarray, rotation: bool):
    """One disk at rest at its static overlap, pushed at its centre by ``levels`` (m0 g)."""
    mass = float(lf.lammps_mass(np.array([RADIUS]))[0])
    overlap = (mass / (K_BOTTOM * math.sqrt(RADIUS))) ** (2.0 / 3.0)
    pos = np.array([[4.0, RADIUS - overlap]])
    lammps.write_data(tmp_path / "disk.data", pos, np.zeros((1, 2)), np.array([RADIUS]), 8.0, 10.0)
    law = lf.FrictionalLaw(K, K_BOTTOM, MU, MU, gamma_t=GAMMA_T, bottom_gamma_t=GAMMA_T)
    push = lf.Push(np.array([0]), np.asarray(levels, dtype=float))
    run = lf.TrajectoryRun(law, DT, M, len(levels), rotation=rotation, push=push)
    lammps.run(lf.trajectory_input("disk.data", run), tmp_path)
    return lf.read_trajectory(tmp_path / "traj.dump", 1), mass, overlap


def _staircase(factors, stair: int) -> np.ndarray:
    """Each force (x, 0) held for ``stair`` chunks."""
    return np.repeat(np.array([[f, 0.0] for f in factors]), stair, axis=0)


def _rate(values: np.ndarray, chunk: int) -> float:
    """d(value)/dt over chunk ``chunk`` (frames chunk and chunk + 1)."""
    return float(values[chunk + 1] - values[chunk]) / (M * DT)


def test_frozen_disk_sticks_below_mu_m_g_and_slides_above(tmp_path):
    """Rotation frozen (``fix nve``): a stick-slip law in its simplest form.

    Below mu m g the contact sticks: the disk sits where its tangential spring
    a k_t (a = sqrt(r delta), k_t = 2/7 k_bottom) balances the push, and returns
    there at every stair, so it never slipped.  Above, it slides with friction
    mu m g exactly and acceleration (F - mu m g) / m.
    """
    stick, slide, stair = [0.2, 0.4, 0.6, 0.8], [1.2, 1.5], 8
    levels = _staircase([f * MU for f in stick + slide], stair)
    t, mass, overlap = _disk_on_bottom(tmp_path, levels, rotation=False)
    x0 = 4.0
    spring = math.sqrt(RADIUS * overlap) * 2.0 / 7.0 * K_BOTTOM
    assert np.all(t.omega == 0.0)
    assert np.allclose(t.wall_force[:, 0, 1], mass, rtol=1e-12, atol=0)
    # lever arm the radius: the torque of the bottom's force is r f_x
    assert np.allclose(t.torque[:, 0], RADIUS * t.wall_force[:, 0, 0], rtol=1e-12, atol=1e-15)
    for s, factor in enumerate(stick):
        end = (s + 1) * stair  # the frame after the stair's last chunk
        push = factor * MU * mass
        assert t.wall_force[end, 0, 0] == pytest.approx(-push, rel=1e-8)
        assert t.pos[end, 0, 0] - x0 == pytest.approx(push / spring, rel=1e-7)
        assert abs(t.vel[end, 0, 0]) < 1e-8
    n_stick = len(stick) * stair
    assert np.max(t.pos[: n_stick + 1, 0, 0] - x0) < MU * mass / spring
    for s, factor in enumerate(slide):
        for chunk in range(n_stick + s * stair + 1, n_stick + (s + 1) * stair):
            push = factor * MU * mass
            assert _rate(t.vel[:, 0, 0], chunk) == pytest.approx(
                (push - MU * mass) / mass, rel=1e-10
            )
            assert t.wall_force[chunk + 1, 0, 0] == pytest.approx(-MU * mass, rel=1e-12)


def test_free_disk_rolls_below_3_5_mu_m_g_and_slips_above(tmp_path):
    """Rotation free (``fix nve/sphere``, I = 2/5 m r^2), pushed by F at its centre.

    Rolling without slipping: a = F / (m + I / r^2) = F / (1.4 m), the contact
    point at rest (v_x + r omega = 0), friction F / 3.5; it needs at most mu m g,
    so F > 3.5 mu m g slips: a = (F - mu m g) / m, d omega / dt = -mu m g r / I.
    A ``disc`` integrator (I = 1/2 m r^2) would roll at F / (1.5 m).
    """
    roll, slip, stair = [0.5, 1.0, 1.5], [2.0, 2.5], 4
    assert max(roll) < 3.5 * MU < min(slip)
    levels = _staircase(roll + slip, stair)
    t, mass, _ = _disk_on_bottom(tmp_path, levels, rotation=True)
    inertia = 0.4 * mass * RADIUS**2
    vx, omega = t.vel[:, 0, 0], t.omega[:, 0]
    for s, force in enumerate(roll):
        last = (s + 1) * stair - 1  # transients have decayed by the stair's last chunk
        assert _rate(vx, last) == pytest.approx(force / (1.4 * mass), rel=1e-9)
        assert _rate(omega, last) == pytest.approx(-force / (1.4 * mass * RADIUS), rel=1e-9)
        assert abs(vx[last + 1] + RADIUS * omega[last + 1]) < 1e-9 * abs(vx[last + 1])
        assert t.wall_force[last + 1, 0, 0] == pytest.approx(-force / 3.5, rel=1e-9)
    n_roll = len(roll) * stair
    for s, force in enumerate(slip):
        for chunk in range(n_roll + s * stair + 1, n_roll + (s + 1) * stair):
            assert _rate(vx, chunk) == pytest.approx((force - MU * mass) / mass, rel=1e-10)
            assert _rate(omega, chunk) == pytest.approx(-MU * mass * RADIUS / inertia, rel=1e-10)
            assert t.wall_force[chunk + 1, 0, 0] == pytest.approx(-MU * mass, rel=1e-12)
            slip_speed = vx[chunk + 1] + RADIUS * omega[chunk + 1]
            assert slip_speed > vx[chunk] + RADIUS * omega[chunk] > 0


def test_oblique_collision_conserves_momentum(tmp_path):
    """Two spinning disks, no gravity: the tangential force is equal and opposite.

    Friction changes the spins (mu = 0.5, the disks meet at 40 degrees off their
    line of approach), the total linear momentum stays what it was to rounding,
    and the data file's omega is LAMMPS's omega_z.
    """
    radius = np.array([0.5, 0.6])
    mass = lf.lammps_mass(radius)
    reach = radius.sum()
    angle = math.radians(40.0)
    pos = np.array(
        [[2.0, 5.0], [2.0 + reach * math.cos(angle) + 0.02, 5.0 + reach * math.sin(angle)]]
    )
    vel = np.array([[1.0, 0.0], [0.0, 0.0]])
    omega = np.array([3.0, -2.0])
    lammps.write_data(tmp_path / "two.data", pos, vel, radius, 8.0, 10.0, omega=omega)
    law = lf.FrictionalLaw(K, K_BOTTOM, MU, MU)
    run = lf.TrajectoryRun(law, 1e-4, 50, 30, gravity=0.0)
    lammps.run(lf.trajectory_input("two.data", run), tmp_path)
    t = lf.read_trajectory(tmp_path / "traj.dump", 2)
    assert np.array_equal(t.omega[0], omega)
    momentum = np.einsum("n,knd->kd", mass, t.vel)
    assert np.allclose(momentum, momentum[0], rtol=0, atol=1e-14)
    assert np.all(t.wall_force == 0.0)
    spin_change = np.abs(t.omega[-1] - omega)
    assert np.all(spin_change > 0.1), spin_change  # friction acted
    assert np.all(t.force[-1] == 0.0)  # separated again


@pytest.fixture(scope="module")
def static_pile(tmp_path_factory):
    """50 disks settled at mu = 0.5 in LAMMPS to a static state, read back."""
    scenario = Scenario("friction_pile", n_particles=50, width=8.0)
    gas = initial_state(scenario, 1)
    work = tmp_path_factory.mktemp("lammps_static")
    lammps.write_data(
        work / "gas.data",
        gas.pos,
        gas.vel,
        gas.radius,
        scenario.width,
        float(gas.pos[:, 1].max() + 10.0),
    )
    gamma_n = 2000.0  # LAMMPS's gamman: about granstudy's 20 at the pile's overlaps
    law = lf.FrictionalLaw(
        K,
        K_BOTTOM,
        MU,
        MU,
        gamma_n=gamma_n,
        gamma_t=gamma_n / 2,
        bottom_gamma_n=gamma_n,
        bottom_gamma_t=gamma_n / 2,
    )
    run = lf.SettleRun(law, DT, 20_000, 400_000, 1e-24, drag=1.0)
    log = lammps.run(lf.settle_input("gas.data", run), work)
    state = lf.read_state(work / "state.dump", scenario.n_particles, scenario.width)
    return scenario, gas, state, log


def test_static_pile_balances_forces_and_torques(static_pile):
    """LAMMPS's static frictional pile passes the balance check of a static packing.

    Every disk's net force (contacts and gravity) below granstudy's force_tol
    (1e-9 m g), its net torque (lever arm the radius) below 1e-9 m g d, and
    |f_t| <= mu f_n at every contact to rounding.
    """
    _, _, s, log = static_pile
    assert "granstudy-settle" in log
    bal = lf.frictional_balance(s.a, s.b, s.fx, s.fz, s.fn, s.ft, s.radius, s.mass, MU, MU)
    assert bal.force_residual < 1e-9
    assert bal.torque_residual < 1e-9
    assert bal.coulomb_excess <= 1e-12
    assert np.all(np.isfinite(bal.mobilisation))
    touching = np.zeros(len(s.radius), dtype=bool)
    touching[s.a] = True
    touching[s.b[s.b >= 0]] = True
    assert touching.all()  # under gravity every disk rests on something
    assert np.sum(s.b < 0) >= 4  # the bottom carries the pile


def test_static_pile_contacts_decode_lammps_forces(static_pile):
    """The contact dumps (pair/local normal + single()'s tangential, wall/gran's contacts)
    add up to LAMMPS's own per-atom totals, and f_n is Hertz of the overlap."""
    _, _, s, _ = static_pile
    bal = lf.frictional_balance(s.a, s.b, s.fx, s.fz, s.fn, s.ft, s.radius, s.mass, MU, MU)
    assert np.max(np.abs(bal.force - s.force)) < 1e-12
    assert np.max(np.abs(bal.torque - s.torque)) < 1e-12
    pair = s.b >= 0
    a, b = s.a[pair], s.b[pair]
    dx = lf.minimum_image(s.pos[a, 0] - s.pos[b, 0], 8.0)
    overlap = s.radius[a] + s.radius[b] - np.hypot(dx, s.pos[a, 1] - s.pos[b, 1])
    r_eff = s.radius[a] * s.radius[b] / (s.radius[a] + s.radius[b])
    assert np.allclose(s.fn[pair], K * np.sqrt(r_eff) * overlap**1.5, rtol=1e-9, atol=0)
    c = s.a[~pair]
    bottom = s.radius[c] - s.pos[c, 1]
    assert np.allclose(
        s.fn[~pair], K_BOTTOM * np.sqrt(s.radius[c]) * bottom**1.5, rtol=1e-9, atol=0
    )
    assert np.all(np.abs(s.ft) > 0)  # friction carries part of the load


def test_lammps_masses_are_lammps_mass(static_pile):
    """:func:`lammps_mass` is LAMMPS's own mass of each radius, bit for bit."""
    _, gas, s, _ = static_pile
    assert np.array_equal(s.radius, gas.radius)
    assert np.array_equal(s.mass, lf.lammps_mass(gas.radius))
