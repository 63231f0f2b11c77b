"""Frictional damped steps: LAMMPS's gran/hertz/history against granstudy, one core each.

Issue 18 asks for a frictional damped step at N = 1180 at least 3x LAMMPS's
``gran/hertz/history`` per particle-step.  Like ``bench_lammps.py`` (whose helpers
this reuses), it takes a settled packing of the scenario (granstudy's frictionless
one, seed 0) and times, alternating the engines, a fixed run of damped dynamics at
a fixed step from it:

- LAMMPS ``pair_style gran/hertz/history`` + ``fix wall/gran hertz/history`` with
  mu = ``--mu`` (Kt = 2/7 Kn, gammat = gamman / 2, ``fix nve/sphere``), serial;
- LAMMPS's frictionless ``pair_style granular`` (the cross-check's law), for scale;
- granstudy's frictionless step (``run_dynamics``);
- granstudy's frictional step (``run_frictional_dynamics``, mu = ``--mu``), once the
  engine has it (skipped with a note before).

    python benchmarks/lammps/bench_lammps_friction.py [--repeats 3] [--fixed-steps 20000]

Prints nanoseconds per particle-step, medians of the repeats, and the ratios.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_lammps

from granstudy import config as gconfig
from granstudy import lammps
from granstudy import lammps_friction as lf
from granstudy.engine.records import Grains, make
from granstudy.packing import fixed_step_rules, kernel_records, make_packing

RATIO = 2.0 / 7.0
DAMPING_RATIO = 0.5


def frictional_engine():
    """granstudy's frictional kernels (spec names), or None before they are merged."""
    try:
        return {
            name: importlib.import_module(f"granstudy.engine.{name}")
            for name in ("friction_dynamics", "records", "hertz")
        }
    except ImportError:
        return None


def granstudy_frictional_run(engine, packing, scenario, dt: float, steps: int, mu: float) -> float:
    """Seconds for ``steps`` frictional damped steps at fixed ``dt`` from the packing."""
    records, hertz = engine["records"], engine["hertz"]
    n = len(packing.radius)
    state = Grains(packing.pos.copy(), np.zeros_like(packing.pos), packing.radius, packing.mass)
    grains, box, law = kernel_records(scenario, state, packing.profile)
    spins = make(
        records.Spins,
        angle=np.zeros(n),
        omega=np.zeros(n),
        inertia=0.4 * packing.mass * packing.radius**2,
    )
    friction = make(
        records.Friction,
        mu=mu,
        bottom_mu=mu,
        stiffness_ratio=RATIO,
        damping=DAMPING_RATIO * scenario.material.damping,
        bottom_damping=DAMPING_RATIO * scenario.bottom_damping,
    )
    history = records.empty_history(n, hertz.bottom_pieces(box.arcs))
    p = scenario.protocol
    step_rule, stop = fixed_step_rules(p, dt, steps)
    tic = time.perf_counter()
    run = engine["friction_dynamics"].run_frictional_dynamics(
        grains, spins, box, law, friction, history, np.zeros((n, 2)), p.skin, step_rule, stop
    )
    wall = time.perf_counter() - tic
    assert run.steps == steps, run
    return wall


def lammps_law(scenario, mu: float) -> lf.FrictionalLaw:
    """gran/hertz/history with the scenario's k and gamma as gamman, gammat = gamman / 2."""
    gamma, bottom_gamma = scenario.material.damping, scenario.bottom_damping
    return lf.FrictionalLaw(
        stiffness=scenario.material.stiffness,
        bottom_stiffness=scenario.bottom_stiffness,
        mu=mu,
        bottom_mu=mu,
        tangential_stiffness_ratio=RATIO,
        gamma_n=gamma,
        gamma_t=DAMPING_RATIO * gamma,
        bottom_gamma_n=bottom_gamma,
        bottom_gamma_t=DAMPING_RATIO * bottom_gamma,
    )


def _ns(wall: float, n: int, steps: int) -> float:
    return 1e9 * wall / (n * steps)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/config.yaml")
    parser.add_argument("--scenario", default="polydisperse_flat")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--fixed-steps", type=int, default=20000)
    parser.add_argument("--dt", type=float, default=5e-4, help="the fixed step of every run")
    parser.add_argument("--mu", type=float, default=0.5)
    args = parser.parse_args()
    bench_lammps.ensure_lammps()
    scenario = gconfig.scenario(gconfig.load(args.config), args.scenario)
    n, steps, dt = scenario.n_particles, args.fixed_steps, args.dt
    k, gamma, p = scenario.material.stiffness, scenario.material.damping, scenario.protocol
    settled = make_packing(scenario, 0)
    engine = frictional_engine()
    if engine is not None:  # JIT: compile before timing
        granstudy_frictional_run(engine, settled, scenario, dt, 10, args.mu)
    bench_lammps.granstudy_fixed_run(settled, scenario, dt, 10)

    tmp = Path(tempfile.mkdtemp(prefix="granstudy-lammps-friction-"))
    lammps.write_data(
        tmp / "settled.data",
        settled.pos,
        np.zeros_like(settled.pos),
        settled.radius,
        scenario.width,
        200.0,
    )
    frictional = lf.fixed_run_input(
        "settled.data", lammps_law(scenario, args.mu), dt, steps, p.skin
    )
    frictionless = lammps.fixed_run_input(
        "settled.data",
        k,
        gamma,
        scenario.bottom_stiffness,
        scenario.bottom_damping,
        dt,
        steps,
        p.skin,
    )
    ns: dict[str, list[float]] = {key: [] for key in ("lammps_mu", "lammps_0", "ours_0", "ours_mu")}
    for rep in range(args.repeats):
        ns["lammps_mu"].append(_ns(bench_lammps.lammps_run(tmp, frictional)[0], n, steps))
        ns["lammps_0"].append(_ns(bench_lammps.lammps_run(tmp, frictionless)[0], n, steps))
        ns["ours_0"].append(
            _ns(bench_lammps.granstudy_fixed_run(settled, scenario, dt, steps), n, steps)
        )
        if engine is not None:
            wall = granstudy_frictional_run(engine, settled, scenario, dt, steps, args.mu)
            ns["ours_mu"].append(_ns(wall, n, steps))
        print(
            f"repeat {rep}: ns per particle-step: "
            + ", ".join(f"{key} {values[-1]:.1f}" for key, values in ns.items() if values),
            flush=True,
        )
    shutil.rmtree(tmp, ignore_errors=True)
    med = {key: statistics.median(values) for key, values in ns.items() if values}
    print()
    print(
        f"{args.scenario}, N = {n}, {steps} damped steps at dt = {dt:g} from a settled "
        f"packing, one core each, medians of {args.repeats} alternating runs "
        "(ns per particle-step):"
    )
    print(f"  LAMMPS gran/hertz/history, mu = {args.mu:g}:  {med['lammps_mu']:.1f}")
    print(f"  LAMMPS granular (frictionless):        {med['lammps_0']:.1f}")
    print(f"  granstudy frictionless:                {med['ours_0']:.1f}")
    if "ours_mu" in med:
        print(f"  granstudy frictional, mu = {args.mu:g}:        {med['ours_mu']:.1f}")
        print(
            f"  granstudy frictional is {med['lammps_mu'] / med['ours_mu']:.1f}x faster than "
            f"LAMMPS (issue 18: >= 3x) and {med['ours_mu'] / med['ours_0']:.2f}x the "
            "frictionless step (issue 18: <= 1.6x)"
        )
    else:
        print(
            "  granstudy frictional: not measured (granstudy.engine.friction_dynamics is missing)"
        )
    print(
        f"  LAMMPS's friction costs {med['lammps_mu'] / med['lammps_0']:.2f}x its frictionless "
        f"step; granstudy frictionless is {med['lammps_0'] / med['ours_0']:.1f}x faster than "
        "LAMMPS frictionless"
    )


if __name__ == "__main__":
    main()
