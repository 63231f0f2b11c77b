"""The same packing physics in LAMMPS, for cross-checks and the speed comparison.

granstudy's (x, z) is LAMMPS's (x, y): a 2D box periodic in x, a flat frictionless
wall at y = 0, gravity along -y.  The contact law is ``pair_style granular`` with
``hertz K gamma`` normal forces, no tangential force and ``damping
mass_velocity``: F = K sqrt(R_eff) delta^(3/2) - gamma m_eff v_n, exactly
granstudy's law (``gran/hertz/history`` would multiply the damping by
sqrt(R_eff delta) and let the total force turn attractive).  LAMMPS computes a
disk's mass from a *sphere's* volume even in 2D, so the density
m0 / (4/3 pi 0.5^3) gives m = m0 (r / 0.5)^3.

The wall has its own Hertz constant and damping (``bottom.stiffness_ratio`` and
``bottom.damping_ratio``): ``fix wall/gran`` takes the same ``hertz K gamma`` model
with R_eff = r and m_eff = m.  Only flat bottoms are exported (``fix wall/gran``
has no arcs).
"""

from __future__ import annotations

import math
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .params import M0, R0

#: Density that gives a disk of radius r the mass m0 (r / 0.5)^3 in LAMMPS.
DENSITY = M0 / (4.0 / 3.0 * math.pi * R0**3)


def lmp_executable() -> str | None:
    """The LAMMPS binary on the PATH, or None."""
    for name in ("lmp", "lmp_serial", "lmp_stable"):
        path = shutil.which(name)
        if path:
            return path
    return None


def write_data(
    path: str | Path,
    pos: np.ndarray,
    vel: np.ndarray,
    radius: np.ndarray,
    width: float,
    height: float,
    omega: np.ndarray | None = None,
) -> None:
    """A LAMMPS data file (atom_style sphere) of a 2D state; ids are index + 1.

    ``omega``, float64 (N,): granstudy's angular velocities (counterclockwise in
    (x, z)), written as LAMMPS's omega_z (the Velocities section of atom_style
    sphere is ``id vx vy vz wx wy wz``); None: the disks do not spin.
    """
    n = len(radius)
    spin = np.zeros(n) if omega is None else np.asarray(omega, dtype=float)
    lines = [
        "granstudy state",
        "",
        f"{n} atoms",
        "1 atom types",
        "",
        f"0.0 {float(width)!r} xlo xhi",
        f"-1.0 {float(height)!r} ylo yhi",
        "-0.5 0.5 zlo zhi",
        "",
        "Atoms # sphere",
        "",
    ]
    lines += [
        f"{i + 1} 1 {2 * float(radius[i])!r} {DENSITY!r} "
        f"{float(pos[i, 0])!r} {float(pos[i, 1])!r} 0.0"
        for i in range(n)
    ]
    lines += ["", "Velocities", ""]
    lines += [
        f"{i + 1} {float(vel[i, 0])!r} {float(vel[i, 1])!r} 0.0 0.0 0.0 {float(spin[i])!r}"
        for i in range(n)
    ]
    Path(path).write_text("\n".join(lines) + "\n")


def _contact(stiffness: float, damping: float) -> str:
    return (
        f"hertz {float(stiffness)!r} {float(damping)!r} tangential linear_nohistory 0 0 "
        "damping mass_velocity"
    )


def _physics(
    stiffness: float, damping: float, bottom_stiffness: float, bottom_damping: float
) -> str:
    return f"""pair_coeff * * {_contact(stiffness, damping)}
fix wall all wall/gran granular {_contact(bottom_stiffness, bottom_damping)} yplane 0.0 NULL
fix_modify wall virial no
"""


def _header(data: str, skin: float, pair_style: str = "pair_style granular\n") -> str:
    return f"""units lj
dimension 2
atom_style sphere
boundary p f p
comm_modify vel yes
read_data {data}
{pair_style}neighbor {skin!r} bin
neigh_modify delay 0 every 1 check yes
"""


@dataclass(frozen=True)
class ProtocolScript:
    """Inputs of a LAMMPS run of granstudy's protocol (fixed step)."""

    stiffness: float
    damping: float
    bottom_stiffness: float
    bottom_damping: float
    dt: float
    settle_min_time: float
    settle_kinetic_energy: float
    settle_max_time: float
    force_tol: float
    max_quench_steps: int
    skin: float = 0.25


def protocol_input(data: str, p: ProtocolScript, mass_min: float) -> str:
    """Damped dynamics until the kinetic energy per particle is below the threshold, then FIRE.

    The FIRE tolerance is per-atom force norm (``min_modify norm max``) at
    ``force_tol * m_min g``: at least as strict as granstudy's |F_i| / (m_i g).
    A ``run 0`` afterwards prints the largest force component with every force
    included: LAMMPS 2021's minimiser leaves ``fix wall/gran`` out (it has no
    minimisation hook), so what it minimises is not the packing's full force.
    """
    min_steps = int(math.ceil(p.settle_min_time / p.dt))
    max_steps = max(int(math.ceil(p.settle_max_time / p.dt)) - min_steps, 1)
    return (
        _header(data, p.skin)
        + _physics(p.stiffness, p.damping, p.bottom_stiffness, p.bottom_damping)
        + f"""fix grav all gravity 1.0 vector 0 -1 0
fix integrate all nve/sphere disc
fix twod all enforce2d
compute kin all ke
variable ke_per_atom equal c_kin/atoms
timestep {p.dt!r}
thermo 10000
run {min_steps}
fix stop all halt 100 v_ke_per_atom < {p.settle_kinetic_energy!r} error continue
run {max_steps}
unfix stop
velocity all set 0.0 0.0 0.0
unfix wall
"""
        + _physics(p.stiffness, 0.0, p.bottom_stiffness, 0.0)
        + f"""min_style fire
min_modify norm max
minimize 0.0 {p.force_tol * mass_min!r} {p.max_quench_steps} {10 * p.max_quench_steps}
variable full_fmax equal fmax
run 0
print "granstudy-check: largest force component with wall and gravity ${{full_fmax}}"
"""
    )


def fixed_run_input(
    data: str,
    stiffness: float,
    damping: float,
    bottom_stiffness: float,
    bottom_damping: float,
    dt: float,
    steps: int,
    skin: float = 0.25,
) -> str:
    """A fixed number of damped steps (the particle-steps-per-second comparison)."""
    physics = _physics(stiffness, damping, bottom_stiffness, bottom_damping)
    return (
        _header(data, skin)
        + physics
        + f"""fix grav all gravity 1.0 vector 0 -1 0
fix integrate all nve/sphere disc
fix twod all enforce2d
timestep {dt!r}
thermo {steps}
run {steps}
"""
    )


def forces_input(
    data: str, stiffness: float, bottom_stiffness: float, dump: str, skin: float = 0.25
) -> str:
    """``run 0`` on a static state: per-atom net force (pair + wall + gravity) to ``dump``."""
    return (
        _header(data, skin)
        + _physics(stiffness, 0.0, bottom_stiffness, 0.0)
        + f"""fix grav all gravity 1.0 vector 0 -1 0
fix integrate all nve/sphere disc
fix twod all enforce2d
compute pairs all pair/local dist fx fy
compute ids all property/local patom1 patom2
dump forces all custom 1 {dump} id fx fy
dump_modify forces sort id format float %.17g
dump contacts all local 1 {dump}.pairs c_ids[1] c_ids[2] c_pairs[1] c_pairs[2] c_pairs[3]
dump_modify contacts format float %.17g
run 0
"""
    )


def run(script: str, workdir: str | Path, timeout: float | None = None) -> str:
    """Run LAMMPS serially on ``script`` in ``workdir``; return its log text."""
    exe = lmp_executable()
    if exe is None:
        raise RuntimeError("LAMMPS (lmp) is not on the PATH; install the Debian package 'lammps'")
    workdir = Path(workdir)
    (workdir / "in.granstudy").write_text(script)
    proc = subprocess.run(
        [exe, "-in", "in.granstudy", "-log", "log.lammps", "-screen", "none"],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )
    log = (workdir / "log.lammps").read_text() if (workdir / "log.lammps").exists() else ""
    if proc.returncode != 0:
        raise RuntimeError(f"LAMMPS failed ({proc.returncode}): {proc.stdout[-2000:]}{log[-2000:]}")
    return log


def read_forces(dump: str | Path, n: int) -> np.ndarray:
    """Per-atom (fx, fy) from a ``dump custom ... id fx fy`` file, float64 (N, 2) by index."""
    lines = Path(dump).read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS")) + 1
    data = np.array([line.split() for line in lines[start : start + n]], dtype=float)
    out = np.zeros((n, 2))
    out[data[:, 0].astype(int) - 1] = data[:, 1:3]
    return out


def read_pairs(dump: str | Path) -> np.ndarray:
    """Pair rows (id1, id2, dist, fx, fy) from the local dump (ids 1-based)."""
    lines = Path(dump).read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ENTRIES")) + 1
    rows = [line.split() for line in lines[start:] if line.strip()]
    return np.array(rows, dtype=float).reshape(-1, 5)
