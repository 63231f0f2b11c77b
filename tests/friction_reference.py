"""A slow, plain statement of the agreed frictional law, for checking the LAMMPS harness.

Written from the law agreed for issue 18, not from any kernel: every
pair i < j at once in numpy (O(N^2), a dense history), a flat bottom z = 0, a fixed
step.  Per contact of overlap delta > 0, n from b to a, t = (-n_z, n_x):

- fn = max(0, K delta^1.5 - gamma_n m_eff v_n), K = k sqrt(R_eff); here gamma_n = 0;
- vtr = (v_a - v_b) - ((v_a - v_b).n) n - (r_a omega_a + r_b omega_b) t;
- on a force evaluation inside a step: xi += vtr dt, then xi -= (xi.n) n;
- fs = -a (k_t xi + m_eff gamma_t vtr), a = sqrt(R_eff delta), k_t = ratio k;
- Coulomb: if |fs| > mu fn: xi = (mu fn/|fs|)(xi + m_eff gamma_t vtr/k_t)
  - m_eff gamma_t vtr/k_t (if xi != 0; else fs = 0) and fs *= mu fn/|fs|;
- force fn n + fs on a, the opposite on b; torques -r_a ft, -r_b ft (ft = fs.t);
- a contact that opens drops its history;
- velocity Verlet: half kicks of v and omega (I = 2/5 m r^2, or inf: frozen), drift,
  forces with the history update, half kicks.

A run is called in chunks, each starting with a force evaluation that does not
update the history (the spec leaves this evaluation open; LAMMPS's setup does not
update it but does apply the Coulomb rescaling, and so does this reference).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Law:
    """The contact law's constants (granstudy's names)."""

    stiffness: float
    bottom_stiffness: float
    mu: float
    bottom_mu: float
    stiffness_ratio: float = 2.0 / 7.0
    gamma_t: float = 0.0
    bottom_gamma_t: float = 0.0


@dataclass
class State:
    """Positions, velocities, spins and the tangential histories (updated in place)."""

    pos: np.ndarray
    vel: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    width: float
    g: float
    xi: np.ndarray = field(init=False)
    xi_bottom: np.ndarray = field(init=False)

    def __post_init__(self):
        n = len(self.radius)
        self.xi = np.zeros((n, n, 2))
        self.xi_bottom = np.zeros((n, 2))


def _coulomb(fs, xi, cap, damp_xi):
    """Cap fs at ``cap`` (rows), rescaling xi; damp_xi = m_eff gamma_t vtr / k_t."""
    size = np.hypot(fs[:, 0], fs[:, 1])
    over = size > cap
    has = np.hypot(xi[:, 0], xi[:, 1]) != 0
    scale = np.where(over, cap / np.where(size > 0, size, 1.0), 1.0)[:, None]
    rescale = (over & has)[:, None]
    xi[:] = np.where(rescale, scale * (xi + damp_xi) - damp_xi, xi)
    fs[:] = np.where(rescale, fs * scale, np.where((over & ~has)[:, None], 0.0, fs))


def _pairs(s: State, law: Law, dt: float, update: bool, force, torque):
    i, j = np.triu_indices(len(s.radius), 1)
    d = s.pos[i] - s.pos[j]
    d[:, 0] -= s.width * np.floor(d[:, 0] / s.width + 0.5)
    r = np.hypot(d[:, 0], d[:, 1])
    touch = r < s.radius[i] + s.radius[j]
    s.xi[i[~touch], j[~touch]] = 0.0
    i, j, d, r = i[touch], j[touch], d[touch], r[touch]
    n = d / r[:, None]
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    ri, rj = s.radius[i], s.radius[j]
    r_eff = ri * rj / (ri + rj)
    m_eff = s.mass[i] * s.mass[j] / (s.mass[i] + s.mass[j])
    delta = ri + rj - r
    fn = np.maximum(0.0, law.stiffness * np.sqrt(r_eff) * delta**1.5)
    dv = s.vel[i] - s.vel[j]
    vt = dv - np.sum(dv * n, axis=1)[:, None] * n
    vtr = vt - (ri * s.omega[i] + rj * s.omega[j])[:, None] * t
    xi = s.xi[i, j]
    if update:
        xi += vtr * dt
        xi -= np.sum(xi * n, axis=1)[:, None] * n
    kt = law.stiffness_ratio * law.stiffness
    a = np.sqrt(r_eff * delta)[:, None]
    fs = -a * (kt * xi + m_eff[:, None] * law.gamma_t * vtr)
    _coulomb(fs, xi, law.mu * fn, m_eff[:, None] * law.gamma_t * vtr / kt)
    s.xi[i, j] = xi
    f = fn[:, None] * n + fs
    ft = np.sum(fs * t, axis=1)
    for axis in (0, 1):
        np.add.at(force[:, axis], i, f[:, axis])
        np.add.at(force[:, axis], j, -f[:, axis])
    np.add.at(torque, i, -ri * ft)
    np.add.at(torque, j, -rj * ft)


def _bottom(s: State, law: Law, dt: float, update: bool, force, torque):
    touch = s.pos[:, 1] < s.radius
    s.xi_bottom[~touch] = 0.0
    c = np.flatnonzero(touch)
    r, m = s.radius[c], s.mass[c]
    delta = r - s.pos[c, 1]
    n, t = np.array([0.0, 1.0]), np.array([-1.0, 0.0])
    fn = np.maximum(0.0, law.bottom_stiffness * np.sqrt(r) * delta**1.5)
    v = s.vel[c]
    vt = v - (v @ n)[:, None] * n
    vtr = vt - (r * s.omega[c])[:, None] * t
    xi = s.xi_bottom[c]
    if update:
        xi += vtr * dt
        xi -= (xi @ n)[:, None] * n
    kt = law.stiffness_ratio * law.bottom_stiffness
    a = np.sqrt(r * delta)[:, None]
    fs = -a * (kt * xi + m[:, None] * law.bottom_gamma_t * vtr)
    _coulomb(fs, xi, law.bottom_mu * fn, m[:, None] * law.bottom_gamma_t * vtr / kt)
    s.xi_bottom[c] = xi
    force[c] += fn[:, None] * n + fs
    torque[c] -= r * (fs @ t)


def forces(s: State, law: Law, push: np.ndarray, dt: float, update: bool):
    """Total force (N, 2) (contacts, gravity, push) and torque (N,); updates the history."""
    force = np.zeros_like(s.pos)
    torque = np.zeros(len(s.radius))
    _pairs(s, law, dt, update, force, torque)
    _bottom(s, law, dt, update, force, torque)
    force[:, 1] -= s.mass * s.g
    return force + push, torque


def run_chunk(s: State, law: Law, push: np.ndarray, dt: float, steps: int):
    """``steps`` velocity-Verlet steps; returns the last force and torque."""
    force, torque = forces(s, law, push, dt, update=False)
    for _ in range(steps):
        s.vel += 0.5 * dt * force / s.mass[:, None]
        s.omega += 0.5 * dt * torque / s.inertia
        s.pos += dt * s.vel
        force, torque = forces(s, law, push, dt, update=True)
        s.vel += 0.5 * dt * force / s.mass[:, None]
        s.omega += 0.5 * dt * torque / s.inertia
    s.pos[:, 0] %= s.width
    return force, torque
