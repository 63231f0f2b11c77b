"""What friction costs: the damped step and the static packing, beside the frictionless ones.

In one run, on one core, medians of ``--repeats`` timings taken in alternation:

- one damped step on the settled pile of a polydisperse_flat packing (N = 1180,
  seed 0), frictionless (:func:`granstudy.engine.dynamics.run_dynamics`) and at
  ``--mu`` (:func:`granstudy.engine.friction_dynamics.run_frictional_dynamics`),
  from the same positions at rest, per particle-step: at a fixed dt (the
  benchmarks' and LAMMPS's comparison: no step bounds computed) and with the
  adaptive step at most that dt (the settling's: the bounds computed every step);
- whole static packings (gas, settling, quench, verification) of seeds
  0 .. ``--seeds`` - 1, frictionless and at ``--mu``, per packing.

    python benchmarks/bench_friction.py [--repeats 5] [--steps 5000] [--seeds 5] [--mu 0.5]

The issue's goals: the frictional step at most 1.6x the frictionless one, the
frictional packing at most 3x.  LAMMPS's frictional step is timed by
benchmarks/lammps/bench_lammps.py.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from granstudy import config as gconfig
from granstudy.engine import dynamics as dyn
from granstudy.engine.friction_dynamics import run_frictional_dynamics
from granstudy.engine.hertz import bottom_pieces
from granstudy.engine.records import Grains, empty_history
from granstudy.friction_packing import friction_record, sphere_spins
from granstudy.packing import fixed_step_rules, kernel_records, make_packing
from granstudy.params import Friction


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/config.yaml")
    parser.add_argument("--scenario", default="polydisperse_flat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--mu", type=float, default=0.5)
    args = parser.parse_args()
    plain = gconfig.scenario(gconfig.load(args.config), args.scenario)
    rough = dataclasses.replace(plain, friction=Friction(mu=args.mu))
    packing = make_packing(plain, 0)
    n = len(packing.radius)
    work = Grains(packing.pos.copy(), np.zeros_like(packing.pos), packing.radius, packing.mass)
    grains, box, law = kernel_records(plain, work, packing.profile)
    dt = 5e-4
    fixed_rule, stop = fixed_step_rules(plain.protocol, dt, args.steps)
    adaptive_rule = fixed_rule._replace(fixed_dt=0.0)
    stop = stop._replace(t_max=1e9)  # the adaptive step may be shorter: count steps only
    friction = friction_record(rough)
    push = np.zeros((n, 2))

    def frictionless(step_rule) -> None:
        work.pos[:] = packing.pos
        work.vel[:] = 0.0
        run = dyn.run_dynamics(grains, box, law, plain.protocol.skin, step_rule, stop)
        assert run.steps == args.steps, run

    def frictional(step_rule) -> None:
        work.pos[:] = packing.pos
        work.vel[:] = 0.0
        spins = sphere_spins(packing.radius, packing.mass)
        history = empty_history(n, bottom_pieces(box.arcs))
        run = run_frictional_dynamics(
            grains, spins, box, law, friction, history, push, plain.protocol.skin, step_rule, stop
        )
        assert run.steps == args.steps, run

    for rule in (fixed_rule, adaptive_rule):  # compile / load the JIT cache
        frictionless(rule), frictional(rule)
    make_packing(rough, 0)
    kinds = [
        (m, e, r)
        for m, r in (("fixed", fixed_rule), ("adaptive", adaptive_rule))
        for e in ("frictionless", "frictional")
    ]
    steps: dict[tuple[str, str], list[float]] = {(m, e): [] for m, e, _ in kinds}
    for _ in range(args.repeats):
        for mode, engine, rule in kinds:
            run = frictionless if engine == "frictionless" else frictional
            tic = time.process_time()
            run(rule)
            steps[(mode, engine)].append((time.process_time() - tic) / (args.steps * n))
    packings: dict[str, list[float]] = {"frictionless": [], "frictional": []}
    for seed in range(args.seeds):
        for name, scenario in (("frictionless", plain), ("frictional", rough)):
            tic = time.process_time()
            make_packing(scenario, seed)
            packings[name].append(time.process_time() - tic)
    step = {k: statistics.median(v) for k, v in steps.items()}
    whole = {k: statistics.median(v) for k, v in packings.items()}
    print(f"{args.scenario}, N = {n}, mu = {args.mu:g}, one core, CPU time, medians")
    for mode in ("fixed", "adaptive"):
        a, b = step[(mode, "frictionless")], step[(mode, "frictional")]
        print(
            f"damped step, {mode} dt (<= {dt:g}), {args.steps} steps x {args.repeats}: "
            f"frictionless {a * 1e9:.1f} ns, frictional {b * 1e9:.1f} ns per particle-step: "
            f"ratio {b / a:.2f} (goal <= 1.6)"
        )
    print(
        f"static packing, seeds 0-{args.seeds - 1}: frictionless {whole['frictionless']:.2f} s, "
        f"frictional {whole['frictional']:.2f} s: ratio "
        f"{whole['frictional'] / whole['frictionless']:.2f} (goal <= 3)"
    )


if __name__ == "__main__":
    main()
