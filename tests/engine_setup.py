"""What the engine's test modules share: scales, the kernels' records, thin calls of the kernels.

The kernels are called directly, through the thin wrappers below that build their
records with :func:`granstudy.engine.records.make`, the constructor
:mod:`granstudy.packing` uses (so that every number has the type the kernels were
compiled for, and numba's cache is reused instead of compiling new specialisations).
The test modules ``test_engine_*.py`` check the kernels against naive references
(``naive.py``) and against the physics they integrate.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

import naive
from granstudy.engine import dynamics as dyn
from granstudy.engine.contacts import contact_list
from granstudy.engine.fire import run_fire
from granstudy.engine.forces import compute_forces, potential_energy
from granstudy.engine.friction import frictional_forces
from granstudy.engine.friction_dynamics import run_frictional_dynamics
from granstudy.engine.friction_fire import run_frictional_fire
from granstudy.engine.gas import place_disks
from granstudy.engine.hertz import bottom_pieces
from granstudy.engine.neighbours import set_up_lists
from granstudy.engine.records import (
    Box,
    FireRule,
    Forces,
    Friction,
    FrictionForces,
    Grains,
    Law,
    Spins,
    StepRule,
    StopRule,
    arcs_of,
    empty_history,
    make,
)
from granstudy.geometry import BottomProfile
from granstudy.packing import disk_mass
from granstudy.params import Arc, Bottom, G, Material

EPS = 1e-3
K = Material(deformation=EPS).stiffness
#: A bottom of another stiffness than the grains' (no round ratio, so that a mix-up shows).
K_BOTTOM = 3.7 * K
WIDTH = 10.0
#: A disk this high never sees the bottom (its bottom test is skipped beyond the skin).
HIGH = 50.0
SKIN = 0.25


def profile_of(bottom: Bottom, width: float = WIDTH) -> BottomProfile:
    return BottomProfile.from_bottom(bottom, width)


def naive_arcs(profile: BottomProfile):
    """The naive reference's description of the same bottom (None for flat)."""
    if profile.n_arcs == 0:
        return None
    return naive.Arcs(
        profile.width,
        [
            (profile.x0[a], profile.x1[a], profile.radius[a], int(profile.sense[a]))
            for a in range(profile.n_arcs)
        ],
    )


def grains(pos, radius, vel=None):
    """The kernels' Grains: ``pos`` and ``vel`` (zeros if None) shared, the masses of the radii."""
    vel = np.zeros_like(pos) if vel is None else vel
    return make(Grains, pos=pos, vel=vel, radius=radius, mass=disk_mass(radius))


def box(profile, g=G, width=None):
    """The kernels' Box of ``profile`` (its period unless ``width`` says otherwise)."""
    width = profile.width if width is None else width
    return make(Box, width=width, g=g, arcs=arcs_of(profile), bottom_top=profile.max_height)


def law(gamma=0.0, k_bottom=K, gamma_bottom=None):
    """The grains' K and ``gamma``; the bottom has K and ``gamma`` unless told otherwise."""
    gamma_bottom = gamma if gamma_bottom is None else gamma_bottom
    return make(Law, stiffness=K, gamma=gamma, bottom_stiffness=k_bottom, bottom_gamma=gamma_bottom)


def step_rule(fixed_dt, dt_max, steps_per_period, steps_per_collision, bottom_substeps=1):
    return make(
        StepRule,
        fixed_dt=fixed_dt,
        dt_max=dt_max,
        steps_per_period=steps_per_period,
        steps_per_collision=steps_per_collision,
        bottom_substeps=bottom_substeps,
    )


def new_forces(n):
    return make(Forces, force=np.zeros((n, 2)), stiff=np.zeros(n))


def pairs(pos, radius, width, skin, capacity=None):
    """The pair list on fresh storage: (n_pairs, pair_idx, pair_par) trimmed to n_pairs."""
    cap = 8 * len(radius) if capacity is None else capacity
    lists = set_up_lists(
        grains(pos.copy(), radius), box(profile_of(Bottom(), width)), law(), skin, cap
    )
    n = lists.n_pairs
    return n, lists.pair_idx[:n], lists.pair_par[:n]


def forces(
    pos,
    vel,
    radius,
    width,
    g,
    gamma,
    profile,
    skin=SKIN,
    bounds=True,
    k_bottom=K,
    gamma_bottom=None,
):
    """compute_forces with fresh lists: (force, stiff, max_overlap, qmax).

    The bottom has the grains' k and gamma unless ``k_bottom`` / ``gamma_bottom`` say otherwise.
    """
    state, container = grains(pos.copy(), radius, vel), box(profile, g, width)
    contact_law = law(gamma, k_bottom, gamma_bottom)
    lists = set_up_lists(state, container, contact_law, skin, 8 * len(radius))
    out = new_forces(len(radius))
    max_ov, qmax = compute_forces(state, container, contact_law, lists, out, bounds)
    return out.force, out.stiff, max_ov, qmax


def energy(pos, vel, radius, width, g, profile, k_bottom=K):
    """Kinetic plus potential (gravity and Hertz) energy from the kernels."""
    state, container, contact_law = (
        grains(pos.copy(), radius),
        box(profile, g, width),
        law(k_bottom=k_bottom),
    )
    lists = set_up_lists(state, container, contact_law, 0.0, 8 * len(radius))
    return dyn.kinetic_energy(vel, disk_mass(radius)) + potential_energy(
        state, container, contact_law, lists
    )


def run(
    pos,
    vel,
    radius,
    *,
    t_max,
    width=WIDTH,
    g=G,
    gamma=0.0,
    profile=None,
    fixed_dt=0.0,
    dt_max=2e-3,
    max_steps=2**62,
    t_min=0.0,
    ke_tol=0.0,
    force_tol=0.0,
    steps_per_period=30.0,
    steps_per_collision=30.0,
    k_bottom=K,
    gamma_bottom=None,
    bottom_substeps=1,
):
    """run_dynamics in place; returns its DynamicsResult (the bottom as in :func:`forces`)."""
    profile = profile_of(Bottom(), width) if profile is None else profile
    stop = make(
        StopRule,
        t_min=t_min,
        t_max=t_max,
        ke_tol=ke_tol,
        force_tol=force_tol,
        check_every=50,
        overlap_limit=0.5,
        floor_z=profile.min_height - 10.0,
        max_steps=max_steps,
    )
    return dyn.run_dynamics(
        grains(pos, radius, vel),
        box(profile, g, width),
        law(gamma, k_bottom, gamma_bottom),
        SKIN,
        step_rule(fixed_dt, dt_max, steps_per_period, steps_per_collision, bottom_substeps),
        stop,
    )


def fire(pos, radius, profile, force_tol=1e-10, max_steps=200_000, k_bottom=K):
    """run_fire in place from rest; returns its FireResult (status, steps, residual, ...)."""
    rule = make(FireRule, dt_start=2e-3, dt_max=4e-3, steps_per_period=3.0)
    stop = make(
        StopRule,
        t_min=0.0,
        t_max=math.inf,
        ke_tol=0.0,
        force_tol=force_tol,
        check_every=50,
        overlap_limit=0.25,
        floor_z=-math.inf,
        max_steps=max_steps,
    )
    return run_fire(grains(pos, radius), box(profile), law(k_bottom=k_bottom), SKIN, rule, stop)


def contacts(pos, radius, profile, k_bottom=K):
    """contact_list: (a, b, fx, fz, overlap, arc)."""
    return contact_list(grains(pos, radius), box(profile), law(k_bottom=k_bottom))


PROFILES = {
    "flat": Bottom(),
    "arcs": Bottom("arcs", arc_radius=4.0),  # strongly curved: R = 4 > W/4 = 2.5
    "cusps": Bottom("arcs", arcs=(Arc(4.0, "convex", 5.0), Arc(4.0, "convex", 5.0))),
}


def gas(rng, n, width, z_low, z_high, speed):
    """A non-overlapping random gas (the kernel used by the protocol) with random velocities."""
    radius = rng.uniform(0.4, 0.6, n)
    pos = np.zeros((n, 2))
    placed, _ = place_disks(
        pos, radius, 0, float(width), float(z_low), float(z_high), rng.random((200 * n, 2)), 0.02
    )
    assert placed == n
    return pos, rng.normal(0.0, speed, (n, 2)), radius


def resting_overlap(r, reff):
    """Overlap of a disk of radius r resting on a body: m g = k sqrt(R_eff) delta^(3/2)."""
    return (disk_mass(r) * G / (K * math.sqrt(reff))) ** (2 / 3)


# --- the frictional engine (issue #18) ---------------------------------------------------

#: LAMMPS's defaults: k_t = 2/7 k, gamma_t = gamma / 2.
KT_RATIO = 2.0 / 7.0
GAMMAT_RATIO = 0.5


#: A friction law as the tests state it: gamma_t as a ratio of the normal damping, the
#: study's way (the kernels' Friction record takes gamma_t itself: :func:`kernel_friction`).
FrictionLaw = namedtuple("FrictionLaw", "mu bottom_mu stiffness_ratio damping_ratio")


def friction(mu, bottom_mu=None, stiffness_ratio=KT_RATIO, damping_ratio=GAMMAT_RATIO):
    """A :data:`FrictionLaw` (the bottom's mu is ``mu`` unless told otherwise)."""
    bottom_mu = mu if bottom_mu is None else bottom_mu
    return FrictionLaw(mu, bottom_mu, stiffness_ratio, damping_ratio)


def kernel_friction(friction_law, contact_law):
    """The kernels' Friction record of a :data:`FrictionLaw` with the normal damping of a Law."""
    return make(
        Friction,
        mu=friction_law.mu,
        bottom_mu=friction_law.bottom_mu,
        stiffness_ratio=friction_law.stiffness_ratio,
        damping=friction_law.damping_ratio * contact_law.gamma,
        bottom_damping=friction_law.damping_ratio * contact_law.bottom_gamma,
    )


def naive_friction(record):
    """The naive reference's description of a Friction record."""
    return {
        "mu": record.mu,
        "bottom_mu": record.bottom_mu,
        "kt_ratio": record.stiffness_ratio,
        "gammat_ratio": record.damping_ratio,
    }


def naive_law(record):
    """The naive reference's description of a Law record."""
    return {
        "k": record.stiffness,
        "gamma": record.gamma,
        "k_bottom": record.bottom_stiffness,
        "gamma_bottom": record.bottom_gamma,
    }


def sphere_inertia(radius):
    """2/5 m r^2: the study's grains are spheres in a plane (masses go as r^3)."""
    return 0.4 * disk_mass(radius) * radius**2


def spins(omega, radius, inertia=None, angle=None):
    """The kernels' Spins: ``omega`` (and ``angle``, zeros if None) shared; 2/5 m r^2 by default."""
    inertia = sphere_inertia(radius) if inertia is None else inertia
    angle = np.zeros_like(omega) if angle is None else angle
    return make(Spins, angle=angle, omega=omega, inertia=np.broadcast_to(inertia, omega.shape))


def frictional_forces_of(
    pos, vel, omega, radius, profile, contact_law, friction_law, xi_pairs, xi_bottom, dt, update
):
    """frictional_forces with fresh lists and displacements given per contact.

    ``xi_pairs`` maps (i, j), i < j, and ``xi_bottom`` maps (i, piece) to a
    displacement (as :func:`naive.frictional_forces`).  Returns (force, torque, pairs,
    bottom, listed): the displacements after the call of every listed pair and of every
    bottom contact that are nonzero, and the set of the listed pairs.
    """
    n = len(radius)
    state, container = grains(pos.copy(), radius, vel.copy()), box(profile)
    lists = set_up_lists(state, container, contact_law, SKIN, 8 * n)
    pair_idx = lists.pair_idx[: lists.n_pairs]
    xi = np.zeros((lists.pair_idx.shape[0], 2))
    for p, (i, j) in enumerate(pair_idx):
        xi[p] = xi_pairs.get((int(i), int(j)), (0.0, 0.0))
    pieces = bottom_pieces(container.arcs)
    bottom_xi = np.zeros((n * pieces, 2))
    for (i, piece), value in xi_bottom.items():
        bottom_xi[i * pieces + piece] = value
    out = FrictionForces(np.zeros((n, 2)), np.zeros(n), np.zeros(n))
    frictional_forces(
        state,
        spins(omega.copy(), radius),
        container,
        contact_law,
        kernel_friction(friction_law, contact_law),
        lists,
        (xi, bottom_xi, None, np.zeros((n, 2))),
        out,
        (dt, update, True),
    )
    pairs = {(int(i), int(j)): xi[p] for p, (i, j) in enumerate(pair_idx) if xi[p].any()}
    bottom = {divmod(c, pieces): bottom_xi[c] for c in range(n * pieces) if bottom_xi[c].any()}
    listed = {(int(i), int(j)) for i, j in pair_idx}
    return out.force, out.torque, pairs, bottom, listed


def fixed_stop(steps, floor_z=-10.0, force_tol=0.0, check_every=50):
    """A StopRule of exactly ``steps`` steps (no other test, unless ``force_tol``)."""
    return make(
        StopRule,
        t_min=0.0,
        t_max=math.inf,
        ke_tol=0.0,
        force_tol=force_tol,
        check_every=check_every,
        overlap_limit=0.5,
        floor_z=floor_z,
        max_steps=steps,
    )


def frictional_run(
    state,
    spin,
    history,
    *,
    steps,
    dt,
    profile=None,
    contact_law=None,
    friction_law,
    push=None,
    skin=SKIN,
    g=G,
):
    """run_frictional_dynamics of exactly ``steps`` fixed steps ``dt``, in place.

    ``state`` is a Grains record (:func:`grains`), ``spin`` a Spins record, ``history`` a
    History; ``contact_law`` defaults to the undamped :func:`law`.  Returns its
    DynamicsResult.
    """
    profile = profile_of(Bottom(), WIDTH) if profile is None else profile
    contact_law = law() if contact_law is None else contact_law
    push = np.zeros_like(state.pos) if push is None else push
    return run_frictional_dynamics(
        state,
        spin,
        box(profile, g),
        contact_law,
        kernel_friction(friction_law, contact_law),
        history,
        push,
        skin,
        step_rule(dt, dt, 30.0, 30.0),
        fixed_stop(steps, profile.min_height - 10.0),
    )


def new_history(n, profile):
    """An empty History for N disks on ``profile``."""
    return empty_history(n, max(profile.n_arcs, 1))


def frictional_fire(
    state,
    spin,
    container,
    contact_law,
    friction_law,
    history,
    *,
    dt_start,
    force_tol=1e-9,
    max_steps=400_000,
    skin=SKIN,
):
    """run_frictional_fire in place (FIRE's rule of the study's quench); returns its FireResult."""
    rule = make(FireRule, dt_start=dt_start, dt_max=1e-2, steps_per_period=3.0)
    stop = make(
        StopRule,
        t_min=0.0,
        t_max=math.inf,
        ke_tol=0.0,
        force_tol=force_tol,
        check_every=50,
        overlap_limit=0.25,
        floor_z=-math.inf,
        max_steps=max_steps,
    )
    record = kernel_friction(friction_law, contact_law)
    return run_frictional_fire(
        state, spin, container, contact_law, record, history, skin, rule, stop
    )
