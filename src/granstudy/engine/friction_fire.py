"""FIRE for frictional disks: positions and angles relaxed together to a static packing.

:mod:`.fire`'s scheme (the same parameters, step cap and free-fall rule) in the
coordinates (x, z, r theta) of every disk, whose generalised forces are (F_x, F_z,
tau / r) and masses (m, m, I / r^2): the power is F . v + tau omega, and the mixing
v <- (1 - alpha) v + alpha |v| F / |F| runs over all three.  Forces are undamped
(no tangential damping either); the tangential springs are elastic while they
stick and their displacements grow with the FIRE steps' actual motions, so FIRE
walks the same frictional landscape as the dynamics.  On P <= 0 the velocities
are zeroed without the half step back of :mod:`.fire`: stepping back would have to
undo the displacements' growth as well.  Converged when both residuals
(:func:`.friction_dynamics.static_residual`) are <= ``force_tol``.
"""

import numpy as np

from ._jit import jit
from .dynamics import DONE, NOT_FINITE, OUT_OF_BUDGET, OVERLAP_BLOWUP, PAIRS_PER_PARTICLE
from .fire import ALPHA_START, DT_MIN_FRACTION, PERIOD_EVERY, adapt, mixing, step_cap
from .forces import max_residual, undamped
from .friction import frictional_forces, undamped_friction
from .friction_dynamics import rebuild_carrying, torque_residual
from .hertz import bottom_pieces
from .neighbours import set_up_lists
from .records import FireResult, FrictionForces
from .tangential import load_history, store_history


@jit
def run_frictional_fire(grains, spins, box, law, friction, history, skin, rule, stop):
    """Relax positions and angles in place until both static residuals are <= ``stop.force_tol``.

    Parameters
    ----------
    grains, spins : records.Grains, records.Spins
        Start state, updated in place; velocities and angular velocities are FIRE's
        work arrays, zeroed at the start.
    box, law, friction
        As :func:`.friction_dynamics.run_frictional_dynamics`; the damping is not used.
    history : records.History
        The contacts' tangential displacements, updated in place.
    skin : float
    rule : records.FireRule
    stop : records.StopRule
        FIRE reads ``force_tol``, ``max_steps`` and ``overlap_limit``.

    Returns
    -------
    records.FireResult
        ``residual`` is the larger of the force and torque residuals.
    """
    n = grains.pos.shape[0]
    grains.vel[:, :] = 0.0
    spins.omega[:] = 0.0
    lists = set_up_lists(grains, box, law, skin, PAIRS_PER_PARTICLE * n)
    xi = np.zeros((lists.pair_idx.shape[0], 2))
    load_history(lists.pair_idx, lists.n_pairs, history, xi)
    bottom_xi = history.bottom.reshape(n * bottom_pieces(box.arcs), 2)
    memory = (xi, bottom_xi, history, np.zeros((n, 2)))
    static = (undamped(law), undamped_friction(friction))
    result, lists, xi = _relax(grains, spins, box, static, lists, memory, rule, stop)
    store_history(lists.pair_idx, lists.n_pairs, xi, history)
    return result


@jit
def _relax(grains, spins, box, laws, lists, memory, rule, stop):
    """:func:`run_frictional_fire` on its lists; returns (result, lists, pair displacements).

    ``laws`` is (law, friction), both undamped.
    """
    law, friction = laws
    n = grains.pos.shape[0]
    out = FrictionForces(np.zeros((n, 2)), np.zeros(n), np.zeros(n))
    inv_mass = 1.0 / grains.mass
    inv_inertia = 1.0 / spins.inertia
    inv_weight_sq = inv_mass * inv_mass / (box.g * box.g)
    half_skin_sq = (0.5 * lists.skin) ** 2
    max_ov, _ = frictional_forces(
        grains, spins, box, law, friction, lists, memory, out, (0.0, False, True)
    )
    cap = step_cap(out.stiff, inv_mass, rule.dt_max, rule.steps_per_period)
    dt = min(rule.dt_start, cap)
    dt_min = DT_MIN_FRACTION * dt
    alpha = ALPHA_START
    n_positive = 0
    residual, power = _measure(grains, spins, out, inv_weight_sq)
    for step in range(stop.max_steps + 1):
        if not np.isfinite(residual):
            return FireResult(NOT_FINITE, step, residual, max_ov), lists, memory[0]
        if residual <= stop.force_tol:
            return FireResult(DONE, step, residual, max_ov), lists, memory[0]
        if step == stop.max_steps:
            break
        n_positive, dt, alpha, passed = adapt(power, step, n_positive, dt, alpha, cap, dt_min)
        if passed:
            _stop(grains, spins, out.force, box.g)
        disp = _mix_and_move(
            grains, spins, out, (inv_mass, inv_inertia), dt, alpha, power, lists.ref
        )
        if not disp <= box.width * box.width:
            return FireResult(NOT_FINITE, step, residual, max_ov), lists, memory[0]
        if disp > half_skin_sq:
            lists, memory = rebuild_carrying(grains, box, law, lists, memory)
        renew = (step + 1) % PERIOD_EVERY == 0  # the bounds give the same forces, bit for bit
        max_ov, _ = frictional_forces(
            grains, spins, box, law, friction, lists, memory, out, (dt, True, renew)
        )
        if renew:
            cap = step_cap(out.stiff, inv_mass, rule.dt_max, rule.steps_per_period)
            dt = min(dt, cap)
        if max_ov > stop.overlap_limit:
            return FireResult(OVERLAP_BLOWUP, step, residual, max_ov), lists, memory[0]
        residual, power = _measure(grains, spins, out, inv_weight_sq)
    return FireResult(OUT_OF_BUDGET, stop.max_steps, residual, max_ov), lists, memory[0]


@jit
def _stop(grains, spins, force, g):
    """The minimum was passed: stop every disk, except one in free fall (see :mod:`.fire`)."""
    vel, mass = grains.vel, grains.mass
    for i in range(mass.shape[0]):
        free = force[i, 0] == 0.0 and force[i, 1] == -g * mass[i]
        if free and vel[i, 1] < 0.0:
            continue
        vel[i, 0] = 0.0
        vel[i, 1] = 0.0
        spins.omega[i] = 0.0


@jit
def _mix_and_move(grains, spins, out, inverse_masses, dt, alpha, power, ref):
    """A semi-implicit Euler step of (x, z, angle) with FIRE's mixing over (x, z, r theta).

    ``inverse_masses`` is (1 / m, 1 / I).  Returns the largest squared displacement
    since the list build at ``ref``.
    """
    inv_mass, inv_inertia = inverse_masses
    pos, vel, radius = grains.pos, grains.vel, grains.radius
    angle, omega = spins.angle, spins.omega
    force, torque = out.force, out.torque
    n = inv_mass.shape[0]
    v2 = 0.0
    f2 = 0.0
    for i in range(n):
        h = dt * inv_mass[i]
        vel[i, 0] += h * force[i, 0]
        vel[i, 1] += h * force[i, 1]
        omega[i] += dt * inv_inertia[i] * torque[i]
        spin = radius[i] * omega[i]
        lever_force = torque[i] / radius[i] if inv_inertia[i] > 0.0 else 0.0
        v2 += vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1] + spin * spin
        f2 += force[i, 0] * force[i, 0] + force[i, 1] * force[i, 1] + lever_force * lever_force
    keep, mix = mixing(power, alpha, v2, f2)
    disp = 0.0
    for i in range(n):
        vel[i, 0] = keep * vel[i, 0] + mix * force[i, 0]
        vel[i, 1] = keep * vel[i, 1] + mix * force[i, 1]
        if inv_inertia[i] > 0.0:
            omega[i] = keep * omega[i] + mix * torque[i] / (radius[i] * radius[i])
        pos[i, 0] += dt * vel[i, 0]
        pos[i, 1] += dt * vel[i, 1]
        angle[i] += dt * omega[i]
        dx = pos[i, 0] - ref[i, 0]
        dz = pos[i, 1] - ref[i, 1]
        disp = max(disp, dx * dx + dz * dz)
    return disp


@jit
def _measure(grains, spins, out, inv_weight_sq):
    """The larger static residual (forces, torques) and the power F . v + tau omega."""
    vel, omega = grains.vel, spins.omega
    force, torque = out.force, out.torque
    power = 0.0
    for i in range(vel.shape[0]):
        power += force[i, 0] * vel[i, 0] + force[i, 1] * vel[i, 1] + torque[i] * omega[i]
    residual = max(max_residual(force, inv_weight_sq), torque_residual(torque, inv_weight_sq))
    return residual, power
