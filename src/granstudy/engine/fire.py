"""FIRE 2.0 energy minimisation for the final quench.

Guénolé et al., Comput. Mater. Sci. 175, 109584 (2020), building on Bitzek et al.,
PRL 97, 170201 (2006): semi-implicit Euler steps, velocity mixing
v <- (1 - alpha) v + alpha |v| F/|F| while the power P = F.v is positive, and on
P <= 0 a half step back, v = 0, a smaller step and alpha reset; the step only
grows after ``N_DELAY`` positive steps, and the first ``N_DELAY`` steps never
shrink it.  Parameters: the defaults of LAMMPS's ``min_style fire`` except
``ALPHA_START`` = 0.1 (Bitzek et al.'s; LAMMPS's alpha0 is 0.25) and the step cap
(docs/protocol.md#quench).  Undamped forces (the
dissipation is irrelevant at rest and slows FIRE down).  Converged when
max_i |F_i| / (m_i g) <= force_tol.  A disk falling without contacts keeps its
velocity through a stop (docs/performance.md#free-fall-in-fire).
"""

import numpy as np

from ._jit import jit
from .dynamics import (
    DONE,
    NOT_FINITE,
    OUT_OF_BUDGET,
    OVERLAP_BLOWUP,
    PAIRS_PER_PARTICLE,
    period_step,
)
from .forces import compute_forces, max_residual, undamped
from .neighbours import rebuild_lists, set_up_lists
from .records import FireResult, Forces

N_DELAY = 20
F_INC = 1.1
F_DEC = 0.5
ALPHA_START = 0.1
F_ALPHA = 0.99
#: Smallest step, as a fraction of the starting step.
DT_MIN_FRACTION = 0.02
#: The step cap from the fastest vibration period is renewed every this many steps: the
#: pile stiffens as FIRE compresses it (most against a stiff bottom), and a cap from the
#: starting state alone let the stiffest contacts go unstable and FIRE cycle without end.
PERIOD_EVERY = 50


@jit
def run_fire(grains, box, law, skin, rule, stop):
    """Minimise the energy in place until the static residual is <= ``stop.force_tol``.

    Parameters
    ----------
    grains : records.Grains
        Start positions, updated in place (x wrapped into [0, W) at every list
        build); the velocities are FIRE's work array, set to zero at the start.
    box, skin
        As in :func:`granstudy.engine.dynamics.run_dynamics`.
    law : records.Law
        Its Hertz constants; FIRE's forces are undamped whatever its damping.
    rule : records.FireRule
        The initial and the largest FIRE step; the step is also kept below
        T / ``rule.steps_per_period``, T the fastest vibration period (Gershgorin's
        bound, :func:`granstudy.engine.dynamics.period_step`) of the current state,
        renewed every ``PERIOD_EVERY`` steps (velocity Verlet diverges beyond T / pi).
    stop : records.StopRule
        FIRE reads ``force_tol``, ``max_steps`` and ``overlap_limit``.

    Returns
    -------
    records.FireResult
    """
    n = grains.pos.shape[0]
    out = Forces(np.zeros((n, 2)), np.zeros(n))
    static = undamped(law)
    grains.vel[:, :] = 0.0
    lists = set_up_lists(grains, box, law, skin, PAIRS_PER_PARTICLE * n)
    half_skin_sq = (0.5 * skin) ** 2
    inv_mass = 1.0 / grains.mass
    inv_weight_sq = inv_mass * inv_mass / (box.g * box.g)  # 1 / (m_i g)^2, for the residual
    max_ov, _ = compute_forces(grains, box, static, lists, out, True)
    cap = step_cap(out.stiff, inv_mass, rule.dt_max, rule.steps_per_period)
    dt = min(rule.dt_start, cap)
    dt_min = DT_MIN_FRACTION * dt
    alpha = ALPHA_START
    n_positive = 0
    residual, power = _measure(out.force, grains.vel, inv_weight_sq)
    for step in range(stop.max_steps + 1):
        if not np.isfinite(residual):
            return FireResult(NOT_FINITE, step, residual, max_ov)
        if residual <= stop.force_tol:
            return FireResult(DONE, step, residual, max_ov)
        if step == stop.max_steps:
            break
        n_positive, dt, alpha, passed = adapt(power, step, n_positive, dt, alpha, cap, dt_min)
        if passed:
            _step_back(grains, out.force, box.g, dt)
        disp = _mix_and_move(grains, out.force, inv_mass, dt, alpha, power, lists.ref)
        if not disp <= box.width * box.width:  # NaN, or a jump across the box in one step
            return FireResult(NOT_FINITE, step, residual, max_ov)
        if disp > half_skin_sq:
            lists = rebuild_lists(grains, box, law, lists)
        renew = (step + 1) % PERIOD_EVERY == 0  # the bounds give the same forces, bit for bit
        max_ov, _ = compute_forces(grains, box, static, lists, out, renew)
        if renew:
            cap = step_cap(out.stiff, inv_mass, rule.dt_max, rule.steps_per_period)
            dt = min(dt, cap)
        if max_ov > stop.overlap_limit:
            return FireResult(OVERLAP_BLOWUP, step, residual, max_ov)
        residual, power = _measure(out.force, grains.vel, inv_weight_sq)
    return FireResult(OUT_OF_BUDGET, stop.max_steps, residual, max_ov)


@jit
def adapt(power, step, n_positive, dt, alpha, cap, dt_min):
    """FIRE's step and mixing after a step of power ``power``: (n_positive, dt, alpha, passed).

    While the power is positive the step grows (to ``cap``) and the mixing fades, after
    ``N_DELAY`` positive steps; otherwise the minimum was passed (``passed``, the caller
    stops the motion): the count restarts and, after the first ``N_DELAY`` steps, the
    step shrinks (to ``dt_min``) and the mixing is reset.
    """
    if power > 0.0:
        n_positive += 1
        if n_positive > N_DELAY:
            dt = min(dt * F_INC, cap)
            alpha *= F_ALPHA
        return n_positive, dt, alpha, False
    if step >= N_DELAY:
        dt = max(dt * F_DEC, dt_min)
        alpha = ALPHA_START
    return 0, dt, alpha, True


@jit
def _step_back(grains, force, g, dt):
    """The minimum was passed: half a step back and stop, except for a disk in free fall.

    A disk falling without contacts (its force is its weight alone, exactly) falls
    on (docs/performance.md#free-fall-in-fire).
    """
    pos, vel, mass = grains.pos, grains.vel, grains.mass
    for i in range(mass.shape[0]):
        free = force[i, 0] == 0.0 and force[i, 1] == -g * mass[i]
        if free and vel[i, 1] < 0.0:
            continue
        pos[i, 0] -= 0.5 * dt * vel[i, 0]
        pos[i, 1] -= 0.5 * dt * vel[i, 1]
        vel[i, 0] = 0.0
        vel[i, 1] = 0.0


@jit
def _mix_and_move(grains, force, inv_mass, dt, alpha, power, ref):
    """A semi-implicit Euler step with FIRE's mixing applied to the new velocity.

    v <- v + dt F / m, then v <- (1 - alpha) v + alpha |v| F / |F| while the power
    is positive, then x <- x + dt v.  Returns the largest squared displacement since
    the list build at ``ref``.
    """
    pos, vel = grains.pos, grains.vel
    n = inv_mass.shape[0]
    v2 = 0.0
    f2 = 0.0
    for i in range(n):
        h = dt * inv_mass[i]
        vel[i, 0] += h * force[i, 0]
        vel[i, 1] += h * force[i, 1]
        v2 += vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        f2 += force[i, 0] * force[i, 0] + force[i, 1] * force[i, 1]
    keep, mix = mixing(power, alpha, v2, f2)
    disp = 0.0
    for i in range(n):
        vel[i, 0] = keep * vel[i, 0] + mix * force[i, 0]
        vel[i, 1] = keep * vel[i, 1] + mix * force[i, 1]
        pos[i, 0] += dt * vel[i, 0]
        pos[i, 1] += dt * vel[i, 1]
        dx = pos[i, 0] - ref[i, 0]
        dz = pos[i, 1] - ref[i, 1]
        disp = max(disp, dx * dx + dz * dz)
    return disp


@jit
def mixing(power, alpha, v2, f2):
    """FIRE's velocity mixing v <- keep v + mix F: (keep, mix), for |v|^2 = v2, |F|^2 = f2.

    (1 - alpha, alpha |v| / |F|) while the power is positive, else no mixing.
    """
    if power > 0.0 and f2 > 0.0:
        return 1.0 - alpha, alpha * np.sqrt(v2 / f2)
    return 1.0, 0.0


@jit
def step_cap(stiff, inv_mass, dt_max, steps_per_period):
    """min(dt_max, T / steps_per_period), T the fastest vibration's period (dt_max: no contact)."""
    w2 = 0.0
    for i in range(stiff.shape[0]):
        w2 = max(w2, stiff[i] * inv_mass[i])
    if w2 == 0.0:
        return dt_max
    return min(dt_max, period_step(w2, steps_per_period))


@jit
def _measure(force, vel, inv_weight_sq):
    """Static residual max |F_i| / (m_i g) and the power F.v of the whole system."""
    power = 0.0
    for i in range(force.shape[0]):
        power += force[i, 0] * vel[i, 0] + force[i, 1] * vel[i, 1]
    return max_residual(force, inv_weight_sq), power
