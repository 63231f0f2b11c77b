"""Damped dynamics: velocity Verlet with an adaptive time step.

The step is chosen anew after every force evaluation as the smallest of

- ``dt_max``;
- T / steps_per_period, with T = 2 pi / omega the period of the fastest
  vibration, bounded (Gershgorin) by omega^2 <= 2 max_i S_i / m_i from the summed
  contact stiffnesses S_i (see :mod:`.forces`);
- t_c / steps_per_collision, with t_c = 3.2181 q_max^(-1/10) the Hertz contact
  duration of the hardest impact among approaching neighbours.

A positive ``fixed_dt`` replaces the rule (the numbers are a
:class:`.records.StepRule`).  Velocity-dependent damping uses the half-step
velocity, as LAMMPS's ``nve`` does.

With ``bottom_substeps`` > 1 the bottom's contacts are sub-cycled (impulse
multiple time stepping, r-RESPA: Tuckerman, Berne and Martyna, J. Chem. Phys. 97,
1990 (1992)): the step is chosen from the pairs alone, and the disks of the bottom
list move through it in up to ``bottom_substeps`` velocity-Verlet substeps under
the bottom's force alone, each chosen by the same rule from the bottom contacts,
between the two half kicks of the pair forces and gravity.  A stiff bottom then
shrinks the substeps of its own layer, not the step of the whole pile.  At most
``bottom_substeps`` substeps per step keep the step below ``bottom_substeps``
times the bottom's own bound: 3 keeps it under half the period of a disk on the
bottom (impulse sub-cycling is unstable near that resonance).
"""

import numpy as np

from ._jit import jit
from .forces import bottom_force, compute_forces, max_residual, undamped
from .neighbours import (
    label_sum,
    rebuild_lists,
    restore_labels,
    set_up_integrator_lists,
)
from .records import DynamicsResult, Forces, Law

#: Hertz contact duration t_c = HERTZ_TC (m_eff / K)^(2/5) v^(-1/5) (Johnson, Contact Mechanics).
HERTZ_TC = 3.2181
#: Pair slots per particle the integrators' lists start with (grown when too few).
PAIRS_PER_PARTICLE = 16

# Status codes returned by the loops (see granstudy.packing for the messages).
DONE = 0
OUT_OF_BUDGET = 1
NOT_FINITE = 2
OVERLAP_BLOWUP = 3
ESCAPED = 4


#: run_dynamics's status while it runs (never returned).
RUNNING = -1


@jit
def period_step(w2, steps_per_period):
    """T / steps_per_period, T = 2 pi / sqrt(2 w2) the fastest vibration's period (Gershgorin).

    ``w2`` is the largest S_i / m_i of the pile (see module doc), > 0.
    """
    return 2.0 * np.pi / np.sqrt(2.0 * w2) / steps_per_period


@jit
def step_from_bounds(w2, qmax, rule):
    """The next time step from the largest S_i / m_i (``w2``) and the largest q (see module doc).

    ``rule`` is a :class:`.records.StepRule`.
    """
    if rule.fixed_dt > 0.0:
        return rule.fixed_dt
    dt = rule.dt_max
    if w2 > 0.0:
        dt = min(dt, period_step(w2, rule.steps_per_period))
    if qmax > 0.0:
        dt = min(dt, HERTZ_TC * qmax**-0.1 / rule.steps_per_collision)
    return dt


@jit
def choose_dt(stiff, mass, qmax, rule):
    """The next time step (see module doc) from per-particle stiffnesses ``stiff``."""
    w2 = 0.0
    for i in range(mass.shape[0]):
        w2 = max(w2, stiff[i] / mass[i])
    return step_from_bounds(w2, qmax, rule)


@jit
def _within_substeps(dt, wall_w2, wall_q, rule):
    """``dt`` cut to what ``rule.bottom_substeps`` substeps of the bottom's own bound cover."""
    return min(dt, rule.bottom_substeps * step_from_bounds(wall_w2, wall_q, rule))


@jit
def _wall_forces(grains, box, law, lists, wall):
    """The bottom's force on every disk of the bottom list into ``wall`` (zero elsewhere).

    Returns the largest overlap, S / m and collision constant q of those contacts
    (the bounds of the substeps; S / m with Gershgorin's factor 2 left to the rule).
    """
    mass = grains.mass
    wall[:, :] = 0.0
    max_ov = w2 = qmax = 0.0
    for b in range(lists.n_bottom):
        i = lists.bottom_idx[b]
        fx, fz, kl, overlap, q = bottom_force(i, grains, box, law, lists.skin, True)
        wall[i, 0] = fx
        wall[i, 1] = fz
        max_ov = max(max_ov, overlap)
        w2 = max(w2, kl / mass[i])
        qmax = max(qmax, q)
    return max_ov, w2, qmax


@jit
def _substeps(grains, box, law, lists, wall, dt, n_sub):
    """Move the disks of the bottom list through ``dt`` in ``n_sub`` velocity-Verlet substeps.

    Under the bottom's force ``wall`` alone (updated in place); the other forces
    kick before and after.  Returns the bounds of :func:`_wall_forces` at the end
    (largest over the substeps for the overlap) and the largest squared
    displacement since the list build of those disks.
    """
    pos, vel, mass = grains.pos, grains.vel, grains.mass
    h = dt / n_sub
    max_ov = w2 = qmax = disp = 0.0
    for b in range(lists.n_bottom):
        i = lists.bottom_idx[b]
        half = 0.5 * h / mass[i]
        kl = q = 0.0
        for _ in range(n_sub):
            vel[i, 0] += half * wall[i, 0]
            vel[i, 1] += half * wall[i, 1]
            pos[i, 0] += h * vel[i, 0]
            pos[i, 1] += h * vel[i, 1]
            fx, fz, kl, overlap, q = bottom_force(i, grains, box, law, lists.skin, True)
            wall[i, 0] = fx
            wall[i, 1] = fz
            vel[i, 0] += half * fx
            vel[i, 1] += half * fz
            max_ov = max(max_ov, overlap)
        w2 = max(w2, kl / mass[i])
        qmax = max(qmax, q)
        dx = pos[i, 0] - lists.ref[i, 0]
        dz = pos[i, 1] - lists.ref[i, 1]
        disp = max(disp, dx * dx + dz * dz)
    return max_ov, w2, qmax, disp


@jit
def kinetic_energy(vel, mass):
    """Total kinetic energy sum 1/2 m v^2 (m0 g d)."""
    e = 0.0
    for i in range(mass.shape[0]):
        e += 0.5 * mass[i] * (vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
    return e


@jit
def _half_kick(i, vel, force, inv_mass, half_dt):
    """Kick disk i by its force over ``half_dt``."""
    h = half_dt * inv_mass[i]
    vel[i, 0] += h * force[i, 0]
    vel[i, 1] += h * force[i, 1]


@jit
def _kick_drift(i, grains, force, inv_mass, half_dt, dt, ref):
    """Half kick and drift disk i; its squared displacement since the list build."""
    pos, vel = grains.pos, grains.vel
    _half_kick(i, vel, force, inv_mass, half_dt)
    pos[i, 0] += dt * vel[i, 0]
    pos[i, 1] += dt * vel[i, 1]
    dx = pos[i, 0] - ref[i, 0]
    dz = pos[i, 1] - ref[i, 1]
    return dx * dx + dz * dz


@jit
def _first_half(grains, force, inv_mass, dt, ref, in_wall_list, split):
    """The first half kick of every disk and the drift of those not sub-cycled.

    Returns the largest squared displacement since the list build of the disks
    drifted.  The plain loop is kept apart from the sub-cycled one: it runs without
    a test per disk.
    """
    vel = grains.vel
    disp = 0.0
    half_dt = 0.5 * dt
    if not split:
        for i in range(inv_mass.shape[0]):
            disp = max(disp, _kick_drift(i, grains, force, inv_mass, half_dt, dt, ref))
        return disp
    for i in range(inv_mass.shape[0]):
        if in_wall_list[i]:  # kicked here, drifts in the substeps
            _half_kick(i, vel, force, inv_mass, half_dt)
            continue
        disp = max(disp, _kick_drift(i, grains, force, inv_mass, half_dt, dt, ref))
    return disp


@jit
def _second_half(grains, out, inv_mass, half_dt, lists, ke_terms):
    """The second half kick; returns (mean kinetic energy, lowest z, largest S_i / m_i).

    The kinetic energy is summed in label order (:func:`.neighbours.label_sum`, with
    ``ke_terms`` (N,) as work array): the same bits whether the lists sort or not.
    """
    pos, vel, mass = grains.pos, grains.vel, grains.mass
    force, stiff = out.force, out.stiff
    n = mass.shape[0]
    ke_sum = 0.0
    zlow = np.inf
    w2 = 0.0
    for i in range(n):
        _half_kick(i, vel, force, inv_mass, half_dt)
        ke_terms[i] = mass[i] * (vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
        ke_sum += ke_terms[i]
        zlow = min(zlow, pos[i, 1])
        w2 = max(w2, stiff[i] * inv_mass[i])
    return 0.5 * label_sum(lists, ke_terms, ke_sum) / n, zlow, w2


@jit
def broken_state(ke, zlow, max_ov, stop):
    """NOT_FINITE, OVERLAP_BLOWUP or ESCAPED when the state is broken, else RUNNING."""
    if not np.isfinite(ke) or not np.isfinite(zlow):
        return NOT_FINITE
    if max_ov > stop.overlap_limit:
        return OVERLAP_BLOWUP
    if zlow < stop.floor_z:
        return ESCAPED
    return RUNNING


@jit
def lowest_z(pos):
    """The lowest particle centre (d)."""
    zlow = np.inf
    for i in range(pos.shape[0]):
        zlow = min(zlow, pos[i, 1])
    return zlow


@jit
def _set_wall_list(in_wall_list, lists):
    """Mark the disks of the bottom list (those the substeps move)."""
    in_wall_list[:] = False
    in_wall_list[lists.bottom_idx[: lists.n_bottom]] = True


@jit
def run_dynamics(grains, box, law, skin, step_rule, stop):
    """Integrate damped dynamics in place until a stop criterion holds.

    Stops with DONE when t >= t_min and either the mean kinetic energy per particle
    is <= ``ke_tol`` (if ke_tol > 0) or the static residual max |F|/(m g), computed
    without damping every ``check_every`` steps, is <= ``force_tol`` (if force_tol > 0).
    Stops with OUT_OF_BUDGET at t >= t_max or after ``max_steps`` steps, NOT_FINITE
    on a NaN/inf, OVERLAP_BLOWUP when an overlap exceeds ``overlap_limit``, and
    ESCAPED when a particle falls below ``floor_z``.

    Parameters
    ----------
    grains : records.Grains
        The state; positions and velocities are updated in place (x wrapped into
        [0, W) at every list build).
    box : records.Box
    law : records.Law
        The grains' Hertz k and damping gamma, the bottom's.
    skin : float
        Verlet skin (d): the lists are rebuilt once a particle has moved skin / 2.
    step_rule : records.StepRule
        The time step (see module doc).
    stop : records.StopRule
        The stop criteria above (sqrt(d/g), m0 g d, d, steps).

    Returns
    -------
    records.DynamicsResult
    """
    # the particles move into cell order at list builds and back at the end (bitwise
    # neutral: :mod:`.neighbours`, docs/performance.md#spatial-order)
    ke = kinetic_energy(grains.vel, grains.mass)
    lists = set_up_integrator_lists(
        grains, box, law, skin, PAIRS_PER_PARTICLE * grains.pos.shape[0]
    )
    result = _run_dynamics(grains, box, law, lists, ke, step_rule, stop)
    restore_labels(grains, lists)
    return result


@jit
def _run_dynamics(grains, box, law, lists, ke, step_rule, stop):
    """:func:`run_dynamics` on lists that may sort, from the total kinetic energy ``ke``."""
    n = grains.pos.shape[0]
    out = Forces(np.zeros((n, 2)), np.zeros(n))
    scratch = Forces(np.zeros((n, 2)), np.zeros(n))
    static = undamped(law)
    inv_mass = 1.0 / grains.mass  # multiplications in the loops below, not divisions
    inv_weight_sq = inv_mass * inv_mass / (box.g * box.g)  # 1 / (m_i g)^2, for the residual
    ke_terms = np.empty(n)
    rebuilds = 1
    half_skin_sq = (0.5 * lists.skin) ** 2
    adaptive = not step_rule.fixed_dt > 0.0  # only the adaptive step needs stiff and qmax
    # sub-cycling: the pair forces (and gravity) without the bottom, the bottom's apart
    split = step_rule.bottom_substeps > 1
    slow = Law(law.stiffness, law.gamma, 0.0, 0.0) if split else law
    wall = np.zeros((n, 2))
    in_wall_list = np.zeros(n, dtype=np.bool_)
    max_ov, qmax = compute_forces(grains, box, slow, lists, out, adaptive)
    wall_ov, wall_w2, wall_q = 0.0, 0.0, 0.0
    if split:
        _set_wall_list(in_wall_list, lists)
        wall_ov, wall_w2, wall_q = _wall_forces(grains, box, law, lists, wall)
    t = 0.0
    step = 0
    dt = choose_dt(out.stiff, grains.mass, qmax, step_rule)
    if split:
        dt = _within_substeps(dt, wall_w2, wall_q, step_rule)
    ke = ke / n
    residual = np.nan
    min_dt = dt
    zlow = lowest_z(grains.pos)
    status = RUNNING
    while status == RUNNING:
        if t >= stop.t_max or step >= stop.max_steps:
            status = OUT_OF_BUDGET
            break
        disp = _first_half(grains, out.force, inv_mass, dt, lists.ref, in_wall_list, split)
        if split:
            sub = step_from_bounds(wall_w2, wall_q, step_rule)
            n_sub = min(int(np.ceil(dt / sub)), step_rule.bottom_substeps) if sub < dt else 1
            wall_ov, wall_w2, wall_q, d2 = _substeps(grains, box, law, lists, wall, dt, n_sub)
            disp = max(disp, d2)
        t += dt
        step += 1
        min_dt = min(min_dt, dt)
        if not disp <= box.width * box.width:  # NaN, or a jump across the box in one step
            status = NOT_FINITE
            break
        if disp > half_skin_sq:
            lists = rebuild_lists(grains, box, law, lists)
            if lists.labels.shape[0] > 0:  # sorted lists: the particles may have moved
                inv_mass = 1.0 / grains.mass
                inv_weight_sq = inv_mass * inv_mass / (box.g * box.g)
            rebuilds += 1
            if split:
                _set_wall_list(in_wall_list, lists)
                wall_ov, wall_w2, wall_q = _wall_forces(grains, box, law, lists, wall)
        max_ov, qmax = compute_forces(grains, box, slow, lists, out, adaptive)
        max_ov = max(max_ov, wall_ov)
        ke, zlow, w2 = _second_half(grains, out, inv_mass, 0.5 * dt, lists, ke_terms)
        status = broken_state(ke, zlow, max_ov, stop)
        if status != RUNNING or t < stop.t_min:
            pass
        elif stop.ke_tol > 0.0 and ke <= stop.ke_tol:
            status = DONE
        elif stop.force_tol > 0.0 and step % stop.check_every == 0:
            compute_forces(grains, box, static, lists, scratch, False)
            residual = max_residual(scratch.force, inv_weight_sq)
            status = DONE if residual <= stop.force_tol else RUNNING
        if status == RUNNING:
            dt = step_from_bounds(w2, qmax, step_rule)
            if split:
                dt = _within_substeps(dt, wall_w2, wall_q, step_rule)
    return DynamicsResult(status, t, step, rebuilds, dt, ke, residual, min_dt, max_ov, zlow)
