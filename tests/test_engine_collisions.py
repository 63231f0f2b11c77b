"""Collisions of two disks and of a disk with the bottom against Hertz; the adaptive step.

The kernels are called through ``engine_setup.py``, which also holds the shared scales.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import naive
from engine_setup import (
    EPS,
    HIGH,
    WIDTH,
    K,
    forces,
    profile_of,
    run,
    step_rule,
)
from granstudy.engine import dynamics as dyn
from granstudy.engine import fire
from granstudy.packing import disk_mass
from granstudy.params import Bottom, G, Protocol


def head_on(r0, r1, v, angle=0.0, gap0=0.05, start=(4.0, HIGH)):
    """Two disks on a line at ``angle`` to +x, ``gap0`` apart, closing at speed v, zero momentum."""
    radius = np.array([r0, r1])
    mass = disk_mass(radius)
    n = np.array([math.cos(angle), math.sin(angle)])
    p0 = np.array(start)
    pos = np.array([p0, p0 + (r0 + r1 + gap0) * n])
    pos[:, 0] %= WIDTH
    vel = np.array([mass[1] * v / mass.sum() * n, -mass[0] * v / mass.sum() * n])
    K_ij = K * math.sqrt(r0 * r1 / (r0 + r1))
    return pos, vel, radius, K_ij, mass.prod() / mass.sum()


def separation(pos, radius):
    """Surface gap of the two disks (minimum image) and the unit vector from 0 to 1."""
    d = pos[1] - pos[0]
    d[0] = naive.min_image(d[0], WIDTH)
    dist = math.hypot(*d)
    return dist - radius.sum(), d / dist


def collide(r0, r1, v, gamma, fixed_dt, angle=0.0, start=(4.0, HIGH), **steps):
    """Run one collision without gravity past its end; return (t_c, restitution, state).

    Outside the contact the motion is exactly uniform (velocity Verlet integrates a
    free particle exactly), so the time spent in contact follows from where the disks
    are at the end: gap(T) = e v (T - gap0 / v - t_c).
    """
    gap0 = 0.05
    pos, vel, radius, K_ij, meff = head_on(r0, r1, v, angle, gap0, start)
    t_end = gap0 / v + 3 * naive.HERTZ_TC * (meff / K_ij) ** 0.4 * v**-0.2
    status, t, *_ = run(
        pos, vel, radius, t_max=t_end, g=0.0, gamma=gamma, fixed_dt=fixed_dt, **steps
    )
    assert status == dyn.OUT_OF_BUDGET  # stopped by t_max, as asked
    gap, n = separation(pos, radius)
    v_sep = float((vel[1] - vel[0]) @ n)
    e = v_sep / v
    t_c = t - gap0 / v - gap / v_sep
    return t_c, e, (pos, vel, radius, K_ij, meff)


def hertz_tc(K_ij, meff, v):
    return naive.HERTZ_TC * (meff / K_ij) ** 0.4 * v**-0.2


@pytest.mark.parametrize("r0, r1", [(0.5, 0.5), (0.4, 0.6)])
@pytest.mark.parametrize("v", [0.3, 1.0, 3.0])
def test_elastic_collision_contact_duration(r0, r1, v):
    """Undamped, fixed dt = 1e-5 (over 2000 steps per contact): Hertz t_c, restitution 1.

    Velocity Verlet errs by O((dt / t_c)^2) ~ 1e-7 here.
    """
    t_c, e, (pos, vel, radius, K_ij, meff) = collide(r0, r1, v, 0.0, 1e-5)
    assert t_c == pytest.approx(hertz_tc(K_ij, meff, v), rel=1e-6)
    assert e == pytest.approx(1.0, abs=1e-8)
    # momentum stays zero and the motion stays on the line of centres
    np.testing.assert_allclose(disk_mass(radius) @ vel, 0.0, atol=1e-12)
    np.testing.assert_allclose(vel[:, 1], 0.0, atol=0)


@pytest.mark.parametrize("angle", [math.pi / 6, -2.0])
def test_oblique_collision_across_the_seam(angle):
    """The same collision along an inclined line through the periodic seam x = 0 / x = W."""
    start = (WIDTH - 0.7, HIGH)  # the second disk starts on the other side of the seam
    t_c, e, (pos, vel, radius, K_ij, meff) = collide(0.45, 0.55, 1.0, 0.0, 1e-5, angle, start)
    assert t_c == pytest.approx(hertz_tc(K_ij, meff, 1.0), rel=1e-6)
    assert e == pytest.approx(1.0, abs=1e-8)
    direction = np.array([math.cos(angle), math.sin(angle)])
    np.testing.assert_allclose(vel[1] / np.linalg.norm(vel[1]), direction, atol=1e-12)
    assert np.all((pos[:, 0] >= 0) & (pos[:, 0] < WIDTH))


@pytest.mark.parametrize("v", [0.3, 3.0])
def test_elastic_collision_adaptive_step(v):
    """The adaptive step (30 steps per Hertz contact) keeps t_c and e to O((1/30)^2)."""
    t_c, e, (_, _, _, K_ij, meff) = collide(0.4, 0.6, v, 0.0, 0.0)
    assert t_c == pytest.approx(hertz_tc(K_ij, meff, v), rel=5e-3)
    assert e == pytest.approx(1.0, abs=3e-3)


@pytest.mark.parametrize("v", [0.3, 3.0, 10.0])
def test_default_adaptive_step_resolves_collisions(v):
    """The default step rule (Protocol's steps per period and per collision, dt_max) keeps
    the contact duration to 0.7 % and the restitution to 1e-3 undamped, 2e-2 damped
    (the damped error is the O(dt) of damping with the half-step velocity)."""
    proto = Protocol()
    steps = {
        "steps_per_period": proto.steps_per_period,
        "steps_per_collision": proto.steps_per_collision,
        "dt_max": proto.dt_max,
    }
    t_c, e, (_, _, _, K_ij, meff) = collide(0.4, 0.6, v, 0.0, 0.0, **steps)
    assert t_c == pytest.approx(hertz_tc(K_ij, meff, v), rel=7e-3)
    assert e == pytest.approx(1.0, abs=1e-3)
    _, e, _ = collide(0.4, 0.6, v, 20.0, 0.0, **steps)
    assert e == pytest.approx(naive.collision(K_ij, meff, v, 20.0)[1], abs=2e-2)


@pytest.mark.parametrize("gamma", [5.0, 20.0, 80.0])
@pytest.mark.parametrize("v", [0.3, 3.0])
def test_damped_collision_against_reference(gamma, v):
    """With damping e < 1, and (e, t_c) equal a fine RK4 integration of the clipped law."""
    t_c, e, (_, _, _, K_ij, meff) = collide(0.4, 0.6, v, gamma, 1e-5)
    t_ref, e_ref = naive.collision(K_ij, meff, v, gamma)
    assert 0 < e < 1
    # the kernel applies damping with the half-step velocity: an O(dt) error, ~ 1e-4 here
    assert e == pytest.approx(e_ref, abs=3e-4)
    assert t_c == pytest.approx(t_ref, rel=2e-4)
    assert t_c > hertz_tc(K_ij, meff, v)  # the clip makes the contact longer, not shorter


def test_restitution_falls_with_damping():
    es = [collide(0.5, 0.5, 1.0, gamma, 1e-5)[1] for gamma in (0.0, 10.0, 40.0)]
    assert es[0] == pytest.approx(1.0, abs=1e-8)
    assert es[0] > es[1] > es[2] > 0


def bounce(ratio, damping_ratio, v, gamma=20.0, r=0.5):
    """A disk hitting the flat bottom at speed v without gravity: (t_c, restitution).

    The bottom's Hertz constant is ``ratio`` k, its damping ``damping_ratio`` gamma; the
    step resolves the contact with about 4000 steps.
    """
    gap0 = 0.01
    k_b = ratio * K
    t_c = naive.HERTZ_TC * (disk_mass(r) / (k_b * math.sqrt(r))) ** 0.4 * v**-0.2
    pos, vel = np.array([[3.0, r + gap0]]), np.array([[0.0, -v]])
    t_end = gap0 / v + 3 * t_c
    status, t, *_ = run(
        pos,
        vel,
        np.array([r]),
        t_max=t_end,
        g=0.0,
        gamma=gamma,
        fixed_dt=t_c / 4000,
        k_bottom=k_b,
        gamma_bottom=damping_ratio * gamma,
    )
    assert status == dyn.OUT_OF_BUDGET and vel[0, 1] > 0
    e = vel[0, 1] / v
    return t - gap0 / v - (pos[0, 1] - r) / vel[0, 1], e


@pytest.mark.parametrize("v", [0.3, 3.0])
def test_bottom_hardness_and_matched_restitution(v):
    """The bottom's own Hertz constant and damping (bottom.stiffness_ratio, damping_ratio).

    Undamped, the contact lasts the Hertz t_c of K = s k sqrt(r), m_eff = m: shorter by
    s^(-2/5).  Damped at the same gamma a stiffer bottom is more elastic; with
    gamma_bottom = gamma (s / 2)^(2/5) the dimensionless damping gamma t_c, and with it
    the restitution, is that of the default bottom (s = 2) at every impact speed.
    """
    m, r = disk_mass(0.5), 0.5
    for s in (2.0, 30.0):
        t_c, e = bounce(s, 1.0, v, gamma=0.0)
        assert t_c == pytest.approx(
            naive.HERTZ_TC * (m / (s * K * math.sqrt(r))) ** 0.4 * v**-0.2, rel=1e-5
        )
        assert e == pytest.approx(1.0, abs=1e-7)
    e_default = bounce(2.0, 1.0, v)[1]
    e_stiff = bounce(30.0, 1.0, v)[1]
    e_matched = bounce(30.0, (30.0 / 2.0) ** 0.4, v)[1]
    assert 0 < e_default < e_stiff < 1
    assert e_matched == pytest.approx(e_default, abs=2e-4)
    assert abs(e_stiff - e_default) > 50 * abs(e_matched - e_default)


@pytest.mark.parametrize("v", [0.1, 1.0, 10.0])
def test_adaptive_step_resolves_the_hardest_collision(v):
    """Two disks about to collide at speed v: dt = t_c(v) / steps_per_collision (Hertz t_c)."""
    pos, vel, radius, K_ij, meff = head_on(0.4, 0.6, v, gap0=0.1)
    _, stiff, _, qmax = forces(pos, vel, radius, WIDTH, 0.0, 0.0, profile_of(Bottom()))
    dt = dyn.choose_dt(stiff, disk_mass(radius), qmax, step_rule(0.0, 1.0, 20.0, 30.0))
    # (the kernel's constant 3.2181 is the exact 3.21807 rounded: 1e-5)
    assert dt == pytest.approx(hertz_tc(K_ij, meff, v) / 30.0, rel=2e-5)
    assert dyn.choose_dt(stiff, disk_mass(radius), qmax, step_rule(1e-7, 1.0, 20.0, 30.0)) == 1e-7
    assert dyn.choose_dt(stiff, disk_mass(radius), qmax, step_rule(0.0, 1e-6, 20.0, 30.0)) == 1e-6


def test_run_dynamics_steps_by_the_collision_rule():
    """The integrator itself (not only choose_dt) takes t_c / 30 for an imminent impact.

    run_dynamics has compute_forces compiled into it; a stale numba cache once kept an
    old collision constant there while choose_dt alone was right.
    """
    pos, vel, radius, K_ij, meff = head_on(0.4, 0.6, 1.0, gap0=0.1)
    status, t, steps, _, dt, *_ = run(pos, vel, radius, t_max=1.0, g=0.0, dt_max=1.0, max_steps=1)
    assert steps == 1 and t == dt
    assert dt == pytest.approx(hertz_tc(K_ij, meff, 1.0) / 30.0, rel=2e-5)


def test_run_dynamics_reports_its_smallest_step():
    """min_dt is the smallest step taken: the impact's t_c / 30 here, neither the first
    step (the disks start beyond the skin: dt_max) nor the last."""
    pos, vel, radius, K_ij, meff = head_on(0.4, 0.6, 1.0, gap0=0.5)
    result = run(pos, vel, radius, t_max=1.5, g=0.0, dt_max=1e-2)
    assert result.status == dyn.OUT_OF_BUDGET and result.steps > 30
    assert result.last_dt == 1e-2  # apart again: nothing bounds the step
    assert result.min_dt <= hertz_tc(K_ij, meff, 1.0) / 30.0 * (1 + 2e-5)  # 3.2181 vs 3.21807
    pos, vel, radius, *_ = head_on(0.4, 0.6, 1.0, gap0=0.1)
    assert run(pos, vel, radius, t_max=0.1, g=0.0, fixed_dt=1e-3).min_dt == 1e-3


def test_stale_kernel_cache_is_dropped(tmp_path):
    """The cache is stamped with the hash of all engine sources and emptied when it changes."""
    from granstudy.engine import _jit

    for name in ("dynamics.run_dynamics-64.py311.nbi", "dynamics.run_dynamics-64.py311.1.nbc"):
        (tmp_path / name).write_text("compiled")
    (tmp_path / "other.txt").write_text("kept")
    assert _jit.drop_stale_cache(tmp_path, "abc") is True
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "granstudy-engine-sources.sha256",
        "other.txt",
    ]
    (tmp_path / "forces.compute_forces-61.py311.nbi").write_text("compiled")
    assert _jit.drop_stale_cache(tmp_path, "abc") is False  # same sources: kept
    assert (tmp_path / "forces.compute_forces-61.py311.nbi").exists()
    assert _jit.drop_stale_cache(tmp_path, "def") is True
    assert not (tmp_path / "forces.compute_forces-61.py311.nbi").exists()
    # the live cache carries the stamp of the sources in use
    live = Path(_jit.FunctionCache(_jit._locate)._cache_path)
    assert (live / _jit.STAMP).read_text() == _jit.sources_digest()


def test_adaptive_step_resolves_the_fastest_vibration():
    """A disk resting on the floor vibrates at omega^2 = (dF/d delta) / m = 1.5 K sqrt(delta) / m.

    The step is 1/steps_per_period of the Gershgorin bound 2 pi / sqrt(2 omega^2).
    """
    r = 0.5
    delta = EPS  # the resting overlap of the reference disk
    pos, vel, radius = np.array([[3.0, r - delta]]), np.zeros((1, 2)), np.array([r])
    _, stiff, _, qmax = forces(pos, vel, radius, WIDTH, G, 0.0, profile_of(Bottom()))
    assert qmax == 0.0
    omega2 = 1.5 * K * math.sqrt(r) * math.sqrt(delta) / disk_mass(r)
    dt = dyn.choose_dt(stiff, disk_mass(radius), qmax, step_rule(0.0, 1.0, 20.0, 30.0))
    assert dt == pytest.approx(2 * math.pi / math.sqrt(2 * omega2) / 20.0, rel=1e-12)
    # the rule keeps at least 20 / sqrt(2) steps per true period
    assert 2 * math.pi / math.sqrt(omega2) / dt >= 20.0 / math.sqrt(2) * (1 - 1e-12)


def test_fire_step_cap_of_a_resting_disk():
    """FIRE's step cap is 2 pi / sqrt(2 S / m) / steps_per_period, S = 1.5 K sqrt(delta).

    Without a contact there is no vibration and the cap is FIRE's largest step.
    """
    r = 0.5
    pos, vel, radius = np.array([[3.0, r - EPS]]), np.zeros((1, 2)), np.array([r])
    inv_mass = 1.0 / disk_mass(radius)
    omega2 = 1.5 * K * math.sqrt(r) * math.sqrt(EPS) * inv_mass[0]
    _, stiff, _, _ = forces(pos, vel, radius, WIDTH, G, 0.0, profile_of(Bottom()))
    assert fire.step_cap(stiff, inv_mass, 1.0, 20.0) == pytest.approx(
        2 * math.pi / math.sqrt(2 * omega2) / 20.0, rel=1e-12
    )
    assert fire.step_cap(stiff, inv_mass, 1e-6, 20.0) == 1e-6  # dt_max is the larger bound
    _, stiff, _, _ = forces(pos + [0.0, 1.0], vel, radius, WIDTH, G, 0.0, profile_of(Bottom()))
    assert fire.step_cap(stiff, inv_mass, 0.25, 20.0) == 0.25


def test_contact_duration_by_stepping():
    """Count the steps with overlap, one run_dynamics call (max_steps = 1) at a time."""
    dt = 1e-4
    pos, vel, radius, K_ij, meff = head_on(0.5, 0.5, 1.0, gap0=0.01)
    touching = []
    for _ in range(2000):
        status, t, steps, *_ = run(pos, vel, radius, t_max=1.0, g=0.0, fixed_dt=dt, max_steps=1)
        assert status == dyn.OUT_OF_BUDGET and steps == 1 and t == dt
        touching.append(separation(pos, radius)[0] < 0)
        if len(touching) > 1 and touching[-2] and not touching[-1]:
            break
    t_c = sum(touching) * dt
    assert abs(t_c - hertz_tc(K_ij, meff, 1.0)) <= dt
