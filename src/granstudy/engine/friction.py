"""Frictional contact forces and torques: Hertz normal forces plus the tangential law.

The normal force of a contact is the frictionless one (:mod:`.forces`):
F_n = max(0, K delta^(3/2) - gamma m_eff v_n).  Beside it acts the tangential
force of :func:`.tangential.tangential_force` (LAMMPS's ``gran/hertz/history``),
with

- a = sqrt(R_eff delta) = K sqrt(delta) / k, k the Hertz constant of the pairs or
  of the bottom;
- k_t = ``friction.stiffness_ratio`` k, gamma_t = ``friction.damping`` (pairs) or
  ``friction.bottom_damping`` (the bottom); 0 in the static forces
  (:func:`undamped_friction`);
- Coulomb's limit mu F_n, ``friction.mu`` for pairs and ``friction.bottom_mu`` at
  the bottom.

The relative velocity of the surfaces at a contact of a and b is
v_a - v_b - (r_a omega_a + r_b omega_b) t with its normal part removed, t = (-n_z,
n_x), n the unit normal from b to a (docs/model.md#friction).  A contact's
tangential force f_t = f_s . t turns both disks by -r f_t (the lever arm is the
radius, as in LAMMPS).

Besides the forces, every evaluation returns the adaptive step's bounds (as
:func:`.forces.compute_forces` with ``bounds``).  The stiffness bound takes the
rotations in: by Gershgorin's theorem, in the coordinates (x, z, r theta) a
contact of normal stiffness S_n and tangential stiffness S_t = a k_t bounds
omega^2 of the translations of each of its disks by 2 (S_n + 2 S_t) / m and of
its rotation by 2 (2 S_t) r^2 / I = 2 (5 S_t) / m for I = 2/5 m r^2.  Each
contact adds the larger, max(S_n + 2 S_t, 5 S_t), to ``out.stiff`` (as the
frictionless ``stiff``, which :func:`.dynamics.choose_dt` divides by the mass and
doubles): a bound for moments of inertia >= 2/5 m r^2 (an infinite one freezes
the rotation).  With k_t / k <= 1/2 (2/7 by default) it is S_n + 2 S_t.
"""

from ._jit import jit
from .hertz import bottom_contact, bottom_pieces, hertz, pair_geometry
from .records import PAIR_K, PAIR_MEFF, PAIR_Q, Friction
from .tangential import tangential_force

#: A contact's bound on its disks' rotation, in units of S_t / m (module doc).
ROTATION_BOUND = 5.0


@jit
def undamped_friction(friction):
    """The same friction without tangential damping: FIRE's, the static residual's."""
    return Friction(friction.mu, friction.bottom_mu, friction.stiffness_ratio, 0.0, 0.0)


@jit
def contact_constants(friction, k, gamma, gamma_t, mu):
    """The constants of one kind of contact: (2 / (3 k), k_t, gamma, gamma_t, mu).

    2 / (3 k) turns the normal stiffness 1.5 K sqrt(delta) into a = K sqrt(delta) / k.
    ``k``, ``gamma`` and ``gamma_t`` are the pairs' or the bottom's Hertz constant,
    normal and tangential damping, ``mu`` their Coulomb coefficient.
    """
    return 2.0 / (3.0 * k), friction.stiffness_ratio * k, gamma, gamma_t, mu


@jit
def contact_force(constants, geometry, motion, xi, c, dt, update):
    """The force of one touching contact on its first body, and its bounds.

    Parameters
    ----------
    constants : tuple
        :func:`contact_constants`.
    geometry : tuple
        (nx, nz, overlap > 0, K, m_eff): the unit normal into the first body, delta
        (d), the Hertz constant (m0 g / d^(3/2)) and the effective mass (m0).
    motion : tuple
        (dvx, dvz, spin): the first body's velocity less the second's (sqrt(g d))
        and r_a omega_a + r_b omega_b (sqrt(g d)).
    xi, c, dt, update
        The displacements and the contact's row, as :func:`.tangential.tangential_force`.

    Returns
    -------
    fx, fz : float
        The total force (m0 g).
    fn, ft : float
        Its normal and tangential components (ft along t = (-n_z, n_x)).
    sliding : bool
    stiffness, tangential_stiffness : float
        dF_n / d(delta) and S_t = a k_t (m0 g / d).
    """
    a_per_stiffness, kt, gamma, gamma_t, mu = constants
    nx, nz, overlap, kk, meff = geometry
    dvx, dvz, spin = motion
    vn = dvx * nx + dvz * nz
    vt = nx * dvz - nz * dvx - spin  # along t = (-n_z, n_x)
    fe, kl = hertz(kk, overlap)
    fn = max(fe - gamma * meff * vn, 0.0)
    scale = kl * a_per_stiffness  # a = sqrt(R_eff delta) = K sqrt(delta) / k
    ft, sliding = tangential_force(
        xi, c, (nx, nz), vt, scale, kt, meff * gamma_t, mu * fn, dt, update
    )
    return fn * nx - nz * ft, fn * nz + nx * ft, fn, ft, sliding, kl, scale * kt


@jit
def frictional_forces(grains, spins, box, law, friction, lists, memory, out, step):
    """Total force and torque on every disk (contacts, bottom, gravity, push), and the bounds.

    Parameters
    ----------
    grains : records.Grains
    spins : records.Spins
        The angular velocities (the tangential velocities and damping); the moments of
        inertia must be >= 2/5 m r^2 (the stiffness bound, see module doc).
    box : records.Box
    law : records.Law
        The Hertz constants and normal damping.
    friction : records.Friction
        Coulomb, the tangential stiffness and damping; the static forces take
        :func:`.forces.undamped` of the law and :func:`undamped_friction`.
    lists : records.Lists
        The Verlet and bottom lists (unsorted: i < j).
    memory : tuple
        (xi, bottom_xi, history, push): float64 (P, 2) the listed pairs' tangential
        displacements (d), row p for pair p, and float64 (N * B, 2) the bottom
        contacts', row i B + a for disk i on piece a, both updated in place (grown,
        projected, cut at sliding, zeroed for contacts apart); the run's
        records.History (not used here); float64 (N, 2) an external force on every
        disk (m0 g), added to gravity.
    out : records.FrictionForces
        Output: force (m0 g), stiffness bound (m0 g / d, see module doc; zeros
        without ``bounds``), torque (m0 g d).
    step : (float, bool, bool)
        (dt, update, bounds): the step the displacements grow over, whether they grow
        and are projected (the step of a run) or the state is only evaluated, and
        whether to compute the adaptive step's bounds (fixed-step runs, FIRE between
        its step-cap renewals and the static residual leave them out).

    Returns
    -------
    max_overlap, qmax : float
        As :func:`.forces.compute_forces` (qmax 0 without ``bounds``).
    """
    mass = grains.mass
    force, stiff, torque = out.force, out.stiff, out.torque
    n = mass.shape[0]
    xi, bottom_xi, _, push = memory
    for i in range(n):
        force[i, 0] = push[i, 0]
        force[i, 1] = -mass[i] * box.g + push[i, 1]
        torque[i] = 0.0
        stiff[i] = 0.0
    max_ov, qmax = _pair_forces(grains, spins, box, law, friction, lists, xi, out, step)
    ov, q = _bottom_forces(grains, spins, box, law, friction, lists, bottom_xi, out, step)
    return max(max_ov, ov), max(qmax, q)


@jit
def _pair_forces(grains, spins, box, law, friction, lists, xi, out, step):
    """The pairs' part of :func:`frictional_forces`."""
    dt, update, bounds = step
    pos, vel, radius = grains.pos, grains.vel, grains.radius
    omega = spins.omega
    force, stiff, torque = out.force, out.stiff, out.torque
    pair_idx, pair_par = lists.pair_idx, lists.pair_par
    constants = contact_constants(friction, law.stiffness, law.gamma, friction.damping, friction.mu)
    max_ov = qmax = 0.0
    for p in range(lists.n_pairs):
        i, j, dx, dz, d, overlap = pair_geometry(p, pos, pair_idx, pair_par, box.width)
        dvx = vel[i, 0] - vel[j, 0]
        dvz = vel[i, 1] - vel[j, 1]
        if bounds and dvx * dx + dvz * dz < 0.0:
            qmax = max(qmax, (dvx * dvx + dvz * dvz) * pair_par[p, PAIR_Q])
        if not overlap > 0.0:
            xi[p, 0] = 0.0
            xi[p, 1] = 0.0
            continue
        inv_d = 1.0 / d
        geometry = (dx * inv_d, dz * inv_d, overlap, pair_par[p, PAIR_K], pair_par[p, PAIR_MEFF])
        motion = (dvx, dvz, radius[i] * omega[i] + radius[j] * omega[j])
        fx, fz, _, ft, _, kl, st = contact_force(constants, geometry, motion, xi, p, dt, update)
        force[i, 0] += fx
        force[i, 1] += fz
        force[j, 0] -= fx
        force[j, 1] -= fz
        torque[i] -= radius[i] * ft
        torque[j] -= radius[j] * ft
        if bounds:
            bound = max(kl + 2.0 * st, ROTATION_BOUND * st)
            stiff[i] += bound
            stiff[j] += bound
        max_ov = max(max_ov, overlap)
    return max_ov, qmax


@jit
def _touches(x, z, r, box, a):
    """Whether a disk at (x, z) of radius r touches piece ``a`` of the bottom."""
    overlap, nx, nz, _ = bottom_contact(x, z, r, box.width, 1.0, box.arcs, a)
    return overlap > 0.0 and not (nx == 0.0 and nz == 0.0)


@jit
def carry_across_joins(x, z, r, box, xi):
    """Move a bottom contact's displacement to the next arc when the contact crosses a join.

    ``xi`` (B, 2) holds the disk's displacement on each piece of the bottom.  A piece
    whose displacement is kept but that the disk no longer touches, beside one that
    it touches without a displacement of its own, is the same contact gone over the
    join between them (a smooth join: the contact point moves on, the contact never
    opens): the displacement goes with it, to be projected into the new tangent
    plane by the step's update.  Otherwise the piece's contact has opened and
    :func:`_bottom_forces` drops it.  At a cusp a disk touches both arcs at once, so
    each keeps its own.
    """
    pieces = xi.shape[0]
    for a in range(pieces):
        if (xi[a, 0] == 0.0 and xi[a, 1] == 0.0) or _touches(x, z, r, box, a):
            continue
        for b in ((a + 1) % pieces, (a - 1 + pieces) % pieces):
            if xi[b, 0] == 0.0 and xi[b, 1] == 0.0 and _touches(x, z, r, box, b):
                xi[b, 0] = xi[a, 0]
                xi[b, 1] = xi[a, 1]
                xi[a, 0] = 0.0
                xi[a, 1] = 0.0
                break


@jit
def _bottom_forces(grains, spins, box, law, friction, lists, bottom_xi, out, step):
    """The bottom's part of :func:`frictional_forces` (the disks of the bottom list)."""
    dt, update, bounds = step
    pos, vel, mass, radius = grains.pos, grains.vel, grains.mass, grains.radius
    force, stiff, torque = out.force, out.stiff, out.torque
    constants = contact_constants(
        friction,
        law.bottom_stiffness,
        law.bottom_gamma,
        friction.bottom_damping,
        friction.bottom_mu,
    )
    pieces = bottom_pieces(box.arcs)
    max_ov = qmax = 0.0
    for b in range(lists.n_bottom):
        i = lists.bottom_idx[b]
        r = radius[i]
        if pos[i, 1] - r - box.bottom_top > lists.skin:
            continue
        if pieces > 1:
            carry_across_joins(
                pos[i, 0], pos[i, 1], r, box, bottom_xi[i * pieces : (i + 1) * pieces]
            )
        vx = vel[i, 0]
        vz = vel[i, 1]
        for a in range(pieces):
            c = i * pieces + a
            overlap, nx, nz, kk = bottom_contact(
                pos[i, 0], pos[i, 1], r, box.width, law.bottom_stiffness, box.arcs, a
            )
            if nx == 0.0 and nz == 0.0:
                bottom_xi[c, 0] = 0.0
                bottom_xi[c, 1] = 0.0
                continue
            if bounds and vx * nx + vz * nz < 0.0 and overlap > -lists.skin:
                qmax = max(qmax, (vx * vx + vz * vz) * (kk / mass[i]) ** 4)
            if not overlap > 0.0:
                bottom_xi[c, 0] = 0.0
                bottom_xi[c, 1] = 0.0
                continue
            geometry = (nx, nz, overlap, kk, mass[i])
            motion = (vx, vz, r * spins.omega[i])
            fx, fz, _, ft, _, kl, st = contact_force(
                constants, geometry, motion, bottom_xi, c, dt, update
            )
            force[i, 0] += fx
            force[i, 1] += fz
            torque[i] -= r * ft
            if bounds:
                stiff[i] += max(kl + 2.0 * st, ROTATION_BOUND * st)
            max_ov = max(max_ov, overlap)
    return max_ov, qmax
