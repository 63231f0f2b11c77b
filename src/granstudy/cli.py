"""Command line: ``granstudy simulate`` writes packings, ``granstudy check`` verifies them."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

if TYPE_CHECKING:
    from .params import Scenario


def _simulate(args: argparse.Namespace) -> int:
    from . import config as cfg
    from .params import ConfigError

    try:
        conf = cfg.load(args.config)
        scenario = cfg.scenario(conf, args.scenario)
    except ConfigError as err:
        print(f"granstudy simulate: {err}", file=sys.stderr)
        return 2
    if len(args.seed) > 1 and "{seed}" not in args.output:
        print(
            "granstudy simulate: with several seeds, --output must contain '{seed}'",
            file=sys.stderr,
        )
        return 2
    if any(s < 0 for s in args.seed):
        print("granstudy simulate: --seed must be >= 0", file=sys.stderr)
        return 2

    from .dataset import OutputError, check_writable

    outputs = {
        seed: Path(args.output.format(seed=seed, scenario=scenario.name)) for seed in args.seed
    }
    try:
        check_writable(outputs.values())
    except OutputError as err:
        print(f"granstudy simulate: {err}; nothing computed", file=sys.stderr)
        return 2
    return _make_packings(scenario, outputs, args.skip_existing)


def _make_packings(scenario: Scenario, outputs: dict[int, Path], skip_existing: bool) -> int:
    """Make and write the packing of each seed (``outputs``: seed -> path); the exit status."""
    from .dataset import DatasetError, OutputError, open_packing, write_packing
    from .packing import PackingError, make_packing
    from .plan import failed_seeds_message

    wanted = scenario.scenario_config()
    failed: list[int] = []
    kept: list[int] = []
    for seed, out in outputs.items():
        tic = time.perf_counter()
        if skip_existing and out.exists():
            try:
                old = open_packing(out)
                if old.attrs["scenario_config"] == wanted and int(old.attrs["seed"]) == seed:
                    print(f"{scenario.name} seed {seed}: kept the existing packing {out}")
                    kept.append(seed)
                    continue
            except DatasetError as err:
                print(f"{scenario.name} seed {seed}: remaking ({err})")
        try:
            packing = make_packing(scenario, seed)
        except PackingError as err:
            print(f"granstudy simulate: {err}", file=sys.stderr)
            failed.append(seed)
            continue
        try:
            write_packing(packing, out)
        except OutputError as err:
            print(f"granstudy simulate: {err}; {_written(outputs, kept, failed)}", file=sys.stderr)
            return 1
        kept.append(seed)
        log = packing.log
        print(
            f"{scenario.name} seed {seed}: {time.perf_counter() - tic:.2f} s; settle "
            f"{log.settle_time:.1f} time units in {log.settle_steps} steps "
            f"({log.wall_settle:.2f} s), quench {log.quench_steps} steps "
            f"({log.wall_quench:.2f} s{', rescued' if log.rescued else ''}) and "
            f"{log.newton_iterations} Newton steps; smallest step {log.smallest_step:.3g}; "
            f"residual {packing.max_residual:.2e}{_torque_note(packing)}; "
            f"{len(packing.contacts.a)} contacts -> {out}",
            flush=True,
        )
    if failed:
        # the workflow's onerror reads this line back (granstudy.plan.failed_seeds)
        print(f"granstudy simulate: {failed_seeds_message(scenario.name, failed)}", file=sys.stderr)
        return 1
    return 0


def _torque_note(packing) -> str:
    """ ", torques 1.2e-10" for a frictional packing (its torque residual), else nothing."""
    return "" if packing.angle is None else f", torques {packing.max_torque_residual:.2e}"


def _written(outputs: dict[int, Path], kept: list[int], failed: list[int]) -> str:
    """Which seeds a batch that stopped short kept (written, intact) and which it did not write."""

    def seeds(which: list[int]) -> str:
        return "seed" + ("s " if len(which) > 1 else " ") + " ".join(map(str, which))

    missing = [s for s in outputs if s not in kept]
    words = [f"kept the packings of {seeds(kept)}" if kept else "no packing written"]
    words.append(f"not written: {seeds(missing)}")
    if failed:
        words[-1] += f" ({seeds(failed)} failed before)"
    return "; ".join(words)


def _check(args: argparse.Namespace) -> int:
    from .check import check_file
    from .dataset import DatasetError

    status = 0
    for path in args.paths:
        tic = time.perf_counter()
        try:
            found = check_file(path)
        except DatasetError as err:
            print(f"FAIL {err}")
            status = 1
            continue
        if found:
            status = 1
            print(f"FAIL {path}: " + "; ".join(found))
        else:
            print(f"ok   {path} ({time.perf_counter() - tic:.2f} s)")
    return status


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="granstudy", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("simulate", help="make verified static packings")
    sim.add_argument("--config", required=True, help="configuration YAML")
    sim.add_argument("--scenario", required=True, help="scenario name in the configuration")
    sim.add_argument("--seed", required=True, type=int, nargs="+", help="seed(s), >= 0")
    sim.add_argument(
        "--output", required=True, help="output netCDF path; may contain {seed} and {scenario}"
    )
    sim.add_argument(
        "--skip-existing",
        action="store_true",
        help="keep an output that already holds a valid packing of this "
        "scenario and seed (resumes an interrupted batch)",
    )
    sim.set_defaults(func=_simulate)
    chk = sub.add_parser("check", help="verify packing files against the contract and the physics")
    chk.add_argument("paths", nargs="+")
    chk.set_defaults(func=_check)
    args = parser.parse_args(argv)
    return args.func(args)


def run() -> NoReturn:
    """The ``granstudy`` command (and ``python -m granstudy``): :func:`main`, then exit at once.

    Once :func:`main` has returned, every file is written and closed; what is left is
    the interpreter's teardown of some 900 modules, numba's and LLVM's among them,
    which costs a simulate process about 0.2 s of CPU (docs/performance.md#start-up).
    So the output streams are flushed and the process ends with ``os._exit``.  An
    exception out of :func:`main` ends the process the ordinary way, with its
    traceback.
    """
    status = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


if __name__ == "__main__":
    run()
