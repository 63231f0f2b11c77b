"""Slow, obvious references for the numba kernels (docs/index.md#tests: one per kernel).

Everything here is plain Python loops over all pairs, O(N^2), written from the
physics of docs/model.md and not from the kernels' code:

- Hertz contact F = k sqrt(R_eff) delta^(3/2), R_eff = r_i r_j / (r_i + r_j);
- a flat bottom (the line z = 0, R_eff = r) or circular arcs (R_eff = r R / (R + r)
  on a convex arc, r R / (R - r) on a concave one), the contact point being the
  point of the arc's circle nearest to the centre, counted when it lies in the
  arc's half-open span [x0, x1);
- viscous normal damping -gamma m_eff v_n, the total normal force clipped at zero;
- gravity -m g along z; periodic in x with the minimum image.
"""

from __future__ import annotations

import math

import numpy as np

#: Hertz contact duration constant: t_c = HERTZ_TC (m_eff / K)^(2/5) v^(-1/5).
#: Energy conservation gives delta_max = (5 m_eff v^2 / (4 K))^(2/5) and
#: t_c = 2 (delta_max / v) int_0^1 dx / sqrt(1 - x^(5/2)), the integral being
#: (2/5) B(2/5, 1/2); so HERTZ_TC = 2.94328 * 1.25^(2/5) = 3.21807 (Johnson,
#: Contact Mechanics, section 11.4).
HERTZ_TC = 2 * 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9) * 1.25**0.4


def min_image(dx: float, width: float) -> float:
    """The periodic image of a horizontal separation closest to zero."""
    return dx - width * round(dx / width)


def pairs_within(pos, radius, width, skin):
    """All pairs i < j with centre distance < r_i + r_j + skin, as a sorted list of (i, j)."""
    n = len(radius)
    out = []
    for i in range(n):
        for j in range(i + 1, n):
            dx = min_image(pos[i, 0] - pos[j, 0], width)
            dz = pos[i, 1] - pos[j, 1]
            if math.hypot(dx, dz) < radius[i] + radius[j] + skin:
                out.append((i, j))
    return out


class Arcs:
    """A periodic arc bottom described independently of granstudy.geometry.

    ``arcs`` is a list of (x0, x1, R, sense) with sense +1 convex (hill) and -1
    concave (valley); each arc ends at z = 0 on both sides of its span.
    """

    def __init__(self, width, arcs):
        self.width = width
        self.arcs = []
        for x0, x1, R, sense in arcs:
            half = (x1 - x0) / 2
            # circle through (x0, 0) and (x1, 0): centre below (convex) or above (concave)
            cz = -sense * math.sqrt(R * R - half * half)
            self.arcs.append((x0, x1, x0 + half, cz, R, sense))

    @classmethod
    def study(cls, width, radius):
        """The study's profile: a convex arc on [0, W/2), a concave one on [W/2, W)."""
        return cls(width, [(0.0, width / 2, radius, 1), (width / 2, width, radius, -1)])

    def height(self, x):
        """z_b(x) at one x, periodic."""
        x = x % self.width
        for x0, x1, cx, cz, R, sense in self.arcs:
            if x0 <= x < x1:
                return cz + sense * math.sqrt(R * R - (x - cx) ** 2)
        raise AssertionError("x outside every arc")

    def contacts(self, x, z, r):
        """List of (arc index, overlap, nx, nz, R_eff) for one disk; n points into the disk."""
        out = []
        for k, (x0, x1, cx, cz, R, sense) in enumerate(self.arcs):
            dx = min_image(x - cx, self.width)
            dz = z - cz
            dist = math.hypot(dx, dz)
            # nearest point of the circle to the centre, and whether the disk is on the solid's side
            px = cx + R * dx / dist
            if not (x0 <= px < x1):
                continue
            if sense > 0:  # hill: the disk is outside the circle, above its centre
                if dz <= 0:
                    continue
                overlap = r - (dist - R)
                n = (dx / dist, dz / dist)
                reff = r * R / (R + r)
            else:  # valley: the disk is inside the circle, below its centre
                if dz >= 0:
                    continue
                overlap = r - (R - dist)
                n = (-dx / dist, -dz / dist)
                reff = r * R / (R - r)
            out.append((k, overlap, n[0], n[1], reff))
        return out


def bottom_contacts(x, z, r, arcs):
    """As :meth:`Arcs.contacts`, with ``arcs = None`` the flat bottom z = 0."""
    if arcs is None:
        return [(0, r - z, 0.0, 1.0, r)]
    return arcs.contacts(x, z, r)


def contact_list(pos, radius, width, k, arcs=None, k_bottom=None):
    """Every touching pair and bottom contact with its undamped Hertz force.

    The bottom contacts use ``k_bottom`` (default: the grains' ``k``).

    Returns a sorted list of (a, b, fx, fz, overlap) with a < b for pairs and b = -1
    for the bottom; (fx, fz) is the force on a exerted by b.
    """
    n = len(radius)
    out = []
    for i, j in pairs_within(pos, radius, width, 0.0):
        dx = min_image(pos[i, 0] - pos[j, 0], width)
        dz = pos[i, 1] - pos[j, 1]
        d = math.hypot(dx, dz)
        delta = radius[i] + radius[j] - d
        reff = radius[i] * radius[j] / (radius[i] + radius[j])
        f = k * math.sqrt(reff) * delta**1.5
        out.append((i, j, f * dx / d, f * dz / d, delta))
    k_bottom = k if k_bottom is None else k_bottom
    for i in range(n):
        for _, delta, nx, nz, reff in bottom_contacts(pos[i, 0], pos[i, 1], radius[i], arcs):
            if delta > 0:
                f = k_bottom * math.sqrt(reff) * delta**1.5
                out.append((i, -1, f * nx, f * nz, delta))
    return sorted(out, key=lambda c: (c[0], c[1]))


def forces(pos, vel, radius, mass, width, g, k, gamma, arcs=None, k_bottom=None, gamma_bottom=None):
    """Total force on every particle (gravity, damped clipped Hertz pairs and bottom).

    The bottom contacts use ``k_bottom`` and ``gamma_bottom`` (default: ``k``, ``gamma``).

    Returns (force (N, 2), stiffness (N,), max_overlap, n_clipped): the stiffness
    is the summed dF/d(delta) = 1.5 K sqrt(delta) of each particle's contacts,
    n_clipped the number of contacts whose damped force would have been attractive.
    """
    n = len(radius)
    force = np.zeros((n, 2))
    stiff = np.zeros(n)
    force[:, 1] = -mass * g
    max_overlap = 0.0
    n_clipped = 0
    for i, j in pairs_within(pos, radius, width, 0.0):
        dx = min_image(pos[i, 0] - pos[j, 0], width)
        dz = pos[i, 1] - pos[j, 1]
        d = math.hypot(dx, dz)
        nx, nz = dx / d, dz / d  # from j to i
        delta = radius[i] + radius[j] - d
        K = k * math.sqrt(radius[i] * radius[j] / (radius[i] + radius[j]))
        meff = mass[i] * mass[j] / (mass[i] + mass[j])
        v_sep = (vel[i, 0] - vel[j, 0]) * nx + (vel[i, 1] - vel[j, 1]) * nz
        f = K * delta**1.5 - gamma * meff * v_sep
        n_clipped += f < 0
        f = max(0.0, f)
        force[i] += (f * nx, f * nz)
        force[j] -= (f * nx, f * nz)
        stiff[i] += 1.5 * K * math.sqrt(delta)
        stiff[j] += 1.5 * K * math.sqrt(delta)
        max_overlap = max(max_overlap, delta)
    k_bottom = k if k_bottom is None else k_bottom
    gamma_bottom = gamma if gamma_bottom is None else gamma_bottom
    for i in range(n):
        for _, delta, nx, nz, reff in bottom_contacts(pos[i, 0], pos[i, 1], radius[i], arcs):
            if delta <= 0:
                continue
            K = k_bottom * math.sqrt(reff)
            v_sep = vel[i, 0] * nx + vel[i, 1] * nz
            f = K * delta**1.5 - gamma_bottom * mass[i] * v_sep
            n_clipped += f < 0
            f = max(0.0, f)
            force[i] += (f * nx, f * nz)
            stiff[i] += 1.5 * K * math.sqrt(delta)
            max_overlap = max(max_overlap, delta)
    return force, stiff, max_overlap, n_clipped


def potential_energy(pos, radius, mass, width, g, k, arcs=None, k_bottom=None):
    """sum m g z + sum over contacts (2/5) K delta^(5/2) (bottom: ``k_bottom``, default ``k``)."""
    e = float(np.sum(mass * g * pos[:, 1]))
    for i, j in pairs_within(pos, radius, width, 0.0):
        d = math.hypot(min_image(pos[i, 0] - pos[j, 0], width), pos[i, 1] - pos[j, 1])
        K = k * math.sqrt(radius[i] * radius[j] / (radius[i] + radius[j]))
        e += 0.4 * K * (radius[i] + radius[j] - d) ** 2.5
    k_bottom = k if k_bottom is None else k_bottom
    for i in range(len(radius)):
        for _, delta, _, _, reff in bottom_contacts(pos[i, 0], pos[i, 1], radius[i], arcs):
            if delta > 0:
                e += 0.4 * k_bottom * math.sqrt(reff) * delta**2.5
    return e


def collision(K, meff, v, gamma=0.0, n_steps=20_000):
    """A head-on two-body Hertz collision, integrated with classical RK4 on the overlap.

    m_eff delta'' = -max(0, K delta^(3/2) + gamma m_eff delta'), delta(0) = 0,
    delta'(0) = v (the approach speed), until delta returns to 0.

    Returns (contact duration, restitution = separation speed / approach speed).
    """
    t_est = HERTZ_TC * (meff / K) ** 0.4 * v**-0.2
    h = 2.0 * t_est / n_steps

    def acc(d, u):
        return -max(0.0, K * max(d, 0.0) ** 1.5 + gamma * meff * u) / meff

    d, u, t = 0.0, v, 0.0
    while True:
        k1d, k1u = u, acc(d, u)
        k2d, k2u = u + 0.5 * h * k1u, acc(d + 0.5 * h * k1d, u + 0.5 * h * k1u)
        k3d, k3u = u + 0.5 * h * k2u, acc(d + 0.5 * h * k2d, u + 0.5 * h * k2u)
        k4d, k4u = u + h * k3u, acc(d + h * k3d, u + h * k3u)
        d_new = d + h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d)
        u_new = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
        if d_new <= 0.0 and t > 0.0:
            # the overlap is back at zero within this step: interpolate linearly
            frac = d / (d - d_new)
            return t + frac * h, -(u + frac * (u_new - u)) / v
        d, u, t = d_new, u_new, t + h
        if t > 10 * t_est:
            raise AssertionError("the reference collision did not end")


def collision_constant(pos, vel, radius, mass, width, k, skin, arcs=None, k_bottom=None):
    """Largest q = |v_rel|^2 (K / m_eff)^4 over approaching bodies closer than ``skin``.

    The Hertz contact duration of an impact at speed v is
    t_c = HERTZ_TC (m_eff / K)^(2/5) v^(-1/5) = HERTZ_TC q^(-1/10).

    Pairs: surface gap below ``skin`` and dv . dx < 0.  Bottom: gap to the bottom
    below ``skin`` (the nearest arc point in the arc's span) and v . n < 0.
    """
    q = 0.0
    for i, j in pairs_within(pos, radius, width, skin):
        dx = min_image(pos[i, 0] - pos[j, 0], width)
        dz = pos[i, 1] - pos[j, 1]
        dv = vel[i] - vel[j]
        if dv[0] * dx + dv[1] * dz < 0:
            K = k * math.sqrt(radius[i] * radius[j] / (radius[i] + radius[j]))
            meff = mass[i] * mass[j] / (mass[i] + mass[j])
            q = max(q, float(dv @ dv) * (K / meff) ** 4)
    k_bottom = k if k_bottom is None else k_bottom
    for i in range(len(radius)):
        for _, delta, nx, nz, reff in bottom_contacts(pos[i, 0], pos[i, 1], radius[i], arcs):
            if -delta < skin and vel[i, 0] * nx + vel[i, 1] * nz < 0:
                q = max(q, float(vel[i] @ vel[i]) * (k_bottom * math.sqrt(reff) / mass[i]) ** 4)
    return q


def frictional_forces(
    pos,
    vel,
    omega,
    radius,
    mass,
    width,
    g,
    law,
    friction,
    xi_pairs,
    xi_bottom,
    dt,
    update,
    arcs=None,
):
    """Forces, torques and updated tangential displacements of frictional disks.

    The law of issue #18 (LAMMPS ``gran/hertz/history``, docs/model.md#friction), contact
    by contact over all pairs and all bottom pieces, with (for a contact of a and b, b the
    bottom or a disk) n the unit vector from b to a, t = (-n_z, n_x), delta > 0:

    - f_n = max(0, K delta^(3/2) - gamma m_eff v_n), K = k sqrt(R_eff);
    - v_tr = (v_a - v_b) - ((v_a - v_b) . n) n - (r_a omega_a + r_b omega_b) t;
    - with ``update``: xi += v_tr dt, then xi -= (xi . n) n;
    - f_s = -sqrt(R_eff delta) (k_t xi + m_eff gamma_t v_tr), k_t = ratio k,
      gamma_t = ratio gamma (the pairs' or the bottom's k and gamma);
    - above mu f_n: xi = (mu f_n / |f_s|) (xi + m_eff gamma_t v_tr / k_t)
      - m_eff gamma_t v_tr / k_t and f_s scaled to mu f_n, or f_s = 0 when the
      displacement (after the growth, before the projection, as LAMMPS's ``shrmag``)
      is zero;
    - a gets f_n n + f_s, b the opposite; both get the torque -r f_s . t.

    ``law`` is a dict (k, gamma, k_bottom, gamma_bottom), ``friction`` a dict (mu,
    bottom_mu, kt_ratio, gammat_ratio); ``xi_pairs`` maps (i, j), i < j, and
    ``xi_bottom`` maps (i, piece) to a displacement (2,) (missing: zero).

    Returns (force (N, 2), torque (N,), pairs, bottom, sliding): the displacements of
    the touching contacts after the evaluation (contacts apart have none), and the set
    of the contacts at the Coulomb limit, as ("pair", i, j) and ("bottom", i, piece).
    """
    n = len(radius)
    force = np.zeros((n, 2))
    force[:, 1] = -mass * g
    torque = np.zeros(n)
    pairs, bottom, sliding = {}, {}, set()

    def contact(a, b, key, n_vec, delta, reff, meff, dv, spin, k, gamma, mu, xi):
        nx, nz = n_vec
        t = np.array([-nz, nx])
        vn = dv[0] * nx + dv[1] * nz
        fn = max(0.0, k * math.sqrt(reff) * delta**1.5 - gamma * meff * vn)
        vtr = dv - vn * np.array([nx, nz]) - spin * t
        xi = np.array(xi, dtype=float)
        if update:
            xi = xi + vtr * dt
        grown = math.hypot(*xi)
        if update:
            xi = xi - (xi @ np.array([nx, nz])) * np.array([nx, nz])
        kt = friction["kt_ratio"] * k
        damp = meff * friction["gammat_ratio"] * gamma
        scale = math.sqrt(reff * delta)
        fs = -scale * (kt * xi + damp * vtr)
        if math.hypot(*fs) > mu * fn:
            sliding.add(key)
            if grown != 0.0:
                ratio = mu * fn / math.hypot(*fs)
                xi = ratio * (xi + damp * vtr / kt) - damp * vtr / kt
                fs = ratio * fs
            else:
                fs = np.zeros(2)
        f = fn * np.array([nx, nz]) + fs
        force[a] += f
        torque[a] -= radius[a] * (fs @ t)
        if b >= 0:
            force[b] -= f
            torque[b] -= radius[b] * (fs @ t)
        return xi

    zero = (0.0, 0.0)
    for i, j in pairs_within(pos, radius, width, 0.0):
        d_vec = np.array([min_image(pos[i, 0] - pos[j, 0], width), pos[i, 1] - pos[j, 1]])
        dist = math.hypot(*d_vec)
        delta = radius[i] + radius[j] - dist
        reff = radius[i] * radius[j] / (radius[i] + radius[j])
        meff = mass[i] * mass[j] / (mass[i] + mass[j])
        spin = radius[i] * omega[i] + radius[j] * omega[j]
        pairs[i, j] = contact(
            i,
            j,
            ("pair", i, j),
            d_vec / dist,
            delta,
            reff,
            meff,
            vel[i] - vel[j],
            spin,
            law["k"],
            law["gamma"],
            friction["mu"],
            xi_pairs.get((i, j), zero),
        )
    for i in range(n):
        for piece, delta, nx, nz, reff in bottom_contacts(pos[i, 0], pos[i, 1], radius[i], arcs):
            if delta <= 0:
                continue
            bottom[i, piece] = contact(
                i,
                -1,
                ("bottom", i, piece),
                (nx, nz),
                delta,
                reff,
                mass[i],
                np.array(vel[i], dtype=float),
                radius[i] * omega[i],
                law["k_bottom"],
                law["gamma_bottom"],
                friction["bottom_mu"],
                xi_bottom.get((i, piece), zero),
            )
    return force, torque, pairs, bottom, sliding
