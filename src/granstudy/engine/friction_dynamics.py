"""Damped dynamics of frictional disks: velocity Verlet of positions and angles.

As :mod:`.dynamics` (the same adaptive step rule, from the stiffness bound of
:mod:`.friction`, which takes the rotations in; the same stop criteria), with

- every disk's angle and angular velocity integrated beside its position, as
  LAMMPS's ``nve/sphere``: half kicks of v by F / m and of omega by tau / I around
  the drift of x and of the angle; the tangential displacements grow with the
  half-step velocities, as the positions do;
- the tangential displacements carried through every list build and handed back
  in the caller's :class:`.records.History`;
- the kinetic energy of the stop test the translational plus the rotational one;
- the static residual the larger of max |F_i| / (m_i g) and max |tau_i| / (m_i g d)
  (d = 1), both undamped;
- an external force ``push`` on every disk (zeros in the study; the tests push a
  disk along the bottom with it).

No bottom sub-cycling, and the lists never sort the particles (the histories are
kept by particle index).
"""

import numpy as np

from ._jit import jit
from .dynamics import (
    DONE,
    NOT_FINITE,
    OUT_OF_BUDGET,
    PAIRS_PER_PARTICLE,
    RUNNING,
    broken_state,
    choose_dt,
    lowest_z,
    step_from_bounds,
)
from .forces import max_residual, undamped
from .friction import frictional_forces, undamped_friction
from .hertz import bottom_pieces
from .neighbours import rebuild_lists, set_up_lists
from .records import DynamicsResult, FrictionForces
from .tangential import load_history, store_history


@jit
def run_frictional_dynamics(
    grains, spins, box, law, friction, history, push, skin, step_rule, stop
):
    """Integrate damped frictional dynamics in place until a stop criterion holds.

    Parameters
    ----------
    grains : records.Grains
        Positions and velocities are updated in place (x wrapped into [0, W) at
        every list build).
    spins : records.Spins
        Angles and angular velocities, updated in place, and moments of inertia.
    box : records.Box
    law : records.Law
    friction : records.Friction
    history : records.History
        The contacts' tangential displacements at the start, updated in place to
        those at the end.
    push : float64 (N, 2)
        An external force on every disk (m0 g).
    skin : float
        Verlet skin (d).
    step_rule : records.StepRule
        The time step; ``bottom_substeps`` is ignored.
    stop : records.StopRule
        As :func:`.dynamics.run_dynamics`; ``ke_tol`` compares the mean kinetic
        energy with rotations, ``force_tol`` both residuals (see module doc).

    Returns
    -------
    records.DynamicsResult
    """
    n = grains.pos.shape[0]
    lists = set_up_lists(grains, box, law, skin, PAIRS_PER_PARTICLE * n)
    xi = np.zeros((lists.pair_idx.shape[0], 2))
    load_history(lists.pair_idx, lists.n_pairs, history, xi)
    bottom_xi = history.bottom.reshape(n * bottom_pieces(box.arcs), 2)
    memory = (xi, bottom_xi, history, push)
    result, lists, xi = _run(grains, spins, box, law, friction, lists, memory, step_rule, stop)
    store_history(lists.pair_idx, lists.n_pairs, xi, history)
    return result


@jit
def static_residual(grains, spins, box, law, friction, lists, memory, scratch, inv_weight_sq):
    """max(max |F_i| / (m_i g), max |tau_i| / (m_i g d)) of the undamped forces of the state.

    On copies of the displacements: evaluating the state leaves them as they are
    (``memory`` as :func:`.friction.frictional_forces` takes it).
    """
    xi, bottom_xi, history, push = memory
    copies = (xi.copy(), bottom_xi.copy(), history, push)
    static = undamped_friction(friction)
    frictional_forces(
        grains, spins, box, undamped(law), static, lists, copies, scratch, (0.0, False, False)
    )
    return max(
        max_residual(scratch.force, inv_weight_sq), torque_residual(scratch.torque, inv_weight_sq)
    )


@jit
def torque_residual(torque, inv_weight_sq):
    """max_i |tau_i| / (m_i g d), d = 1 (``inv_weight_sq`` = 1 / (m_i g)^2)."""
    residual_sq = 0.0
    for i in range(torque.shape[0]):
        residual_sq = max(residual_sq, torque[i] * torque[i] * inv_weight_sq[i])
    return np.sqrt(residual_sq)


@jit
def _first_half(grains, spins, out, inv_mass, inv_inertia, dt, ref):
    """Half kicks and drifts of positions and angles; the largest squared displacement."""
    pos, vel = grains.pos, grains.vel
    angle, omega = spins.angle, spins.omega
    force, torque = out.force, out.torque
    half_dt = 0.5 * dt
    disp = 0.0
    for i in range(inv_mass.shape[0]):
        h = half_dt * inv_mass[i]
        vel[i, 0] += h * force[i, 0]
        vel[i, 1] += h * force[i, 1]
        omega[i] += half_dt * inv_inertia[i] * torque[i]
        pos[i, 0] += dt * vel[i, 0]
        pos[i, 1] += dt * vel[i, 1]
        angle[i] += dt * omega[i]
        dx = pos[i, 0] - ref[i, 0]
        dz = pos[i, 1] - ref[i, 1]
        disp = max(disp, dx * dx + dz * dz)
    return disp


@jit
def _second_half(grains, spins, out, inv_mass, inv_inertia, half_dt):
    """The second half kicks; returns (mean kinetic energy with rotations, lowest z, w2)."""
    pos, vel, mass = grains.pos, grains.vel, grains.mass
    omega, inertia = spins.omega, spins.inertia
    force, torque, stiff = out.force, out.torque, out.stiff
    n = mass.shape[0]
    ke = 0.0
    zlow = np.inf
    w2 = 0.0
    for i in range(n):
        h = half_dt * inv_mass[i]
        vel[i, 0] += h * force[i, 0]
        vel[i, 1] += h * force[i, 1]
        omega[i] += half_dt * inv_inertia[i] * torque[i]
        ke += mass[i] * (vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
        if inv_inertia[i] > 0.0:
            ke += inertia[i] * omega[i] * omega[i]
        zlow = min(zlow, pos[i, 1])
        w2 = max(w2, stiff[i] * inv_mass[i])
    return 0.5 * ke / n, zlow, w2


@jit
def rebuild_carrying(grains, box, law, lists, memory):
    """Rebuild the lists, carrying the pairs' displacements over; returns (lists, memory)."""
    xi, bottom_xi, history, push = memory
    store_history(lists.pair_idx, lists.n_pairs, xi, history)
    lists = rebuild_lists(grains, box, law, lists)
    if xi.shape[0] < lists.pair_idx.shape[0]:
        xi = np.zeros((lists.pair_idx.shape[0], 2))
    load_history(lists.pair_idx, lists.n_pairs, history, xi)
    return lists, (xi, bottom_xi, history, push)


@jit
def _run(grains, spins, box, law, friction, lists, memory, step_rule, stop):
    """:func:`run_frictional_dynamics` on its lists; returns (result, lists, pair displacements)."""
    n = grains.pos.shape[0]
    out = FrictionForces(np.zeros((n, 2)), np.zeros(n), np.zeros(n))
    scratch = FrictionForces(np.zeros((n, 2)), np.zeros(n), np.zeros(n))
    inv_mass = 1.0 / grains.mass
    inv_inertia = 1.0 / spins.inertia
    inv_weight_sq = inv_mass * inv_mass / (box.g * box.g)
    half_skin_sq = (0.5 * lists.skin) ** 2
    rebuilds = 1
    adaptive = not step_rule.fixed_dt > 0.0  # only the adaptive step needs the bounds
    max_ov, qmax = frictional_forces(
        grains, spins, box, law, friction, lists, memory, out, (0.0, False, adaptive)
    )
    dt = choose_dt(out.stiff, grains.mass, qmax, step_rule)
    t = 0.0
    step = 0
    ke = np.nan
    residual = np.nan
    min_dt = dt
    zlow = lowest_z(grains.pos)
    status = RUNNING
    while status == RUNNING:
        if t >= stop.t_max or step >= stop.max_steps:
            status = OUT_OF_BUDGET
            break
        disp = _first_half(grains, spins, out, inv_mass, inv_inertia, dt, lists.ref)
        t += dt
        step += 1
        min_dt = min(min_dt, dt)
        if not disp <= box.width * box.width:  # NaN, or a jump across the box in one step
            status = NOT_FINITE
            break
        if disp > half_skin_sq:
            lists, memory = rebuild_carrying(grains, box, law, lists, memory)
            rebuilds += 1
        max_ov, qmax = frictional_forces(
            grains, spins, box, law, friction, lists, memory, out, (dt, True, adaptive)
        )
        ke, zlow, w2 = _second_half(grains, spins, out, inv_mass, inv_inertia, 0.5 * dt)
        status = broken_state(ke, zlow, max_ov, stop)
        if status != RUNNING or t < stop.t_min:
            pass
        elif stop.ke_tol > 0.0 and ke <= stop.ke_tol:
            status = DONE
        elif stop.force_tol > 0.0 and step % stop.check_every == 0:
            residual = static_residual(
                grains, spins, box, law, friction, lists, memory, scratch, inv_weight_sq
            )
            status = DONE if residual <= stop.force_tol else RUNNING
        if status == RUNNING:
            dt = step_from_bounds(w2, qmax, step_rule)
    result = DynamicsResult(status, t, step, rebuilds, dt, ke, residual, min_dt, max_ov, zlow)
    return result, lists, memory[0]
