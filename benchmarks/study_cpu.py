"""What a study cost, from the benchmark files its jobs wrote (results/benchmarks/).

    python benchmarks/study_cpu.py [--results results] [--cores 2] [--only PREFIX ...]
        [--name friction --describe "..." --update-readme]

Snakemake writes one TSV per job (``benchmark:`` of every rule): its wall time and
its CPU time.  The sum of the CPU times over the simulate jobs (and the others),
divided by the cores, is what the study takes on that many otherwise idle cores: a
measure that holds when the study ran beside other work, where its own wall time
does not.  ``--only`` keeps the jobs whose scenario (or sweep) starts with one of the
prefixes.  With ``--update-readme`` the result becomes the ``--name`` line of
README.md's timings block (as ``benchmarks/time_study.py`` writes its lines).
"""

from __future__ import annotations

import argparse
import csv
import platform
import sys
from collections import defaultdict
from datetime import date
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from time_study import update_readme


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="results")
    parser.add_argument("--cores", type=int, default=2)
    parser.add_argument("--only", nargs="*", default=[])
    parser.add_argument("--name", default=None, help="the README timings line to write")
    parser.add_argument("--describe", default="", help="what the study is, for that line")
    parser.add_argument("--update-readme", action="store_true")
    args = parser.parse_args()
    root = Path(args.results) / "benchmarks"
    cpu: dict[str, float] = defaultdict(float)
    jobs: dict[str, int] = defaultdict(int)
    for tsv in sorted(root.rglob("*.tsv")):
        rule = tsv.relative_to(root).parts[0]
        scenario = tsv.parent.name if tsv.parent != root / rule else tsv.stem
        if args.only and not any(scenario.startswith(p) for p in args.only):
            continue
        with tsv.open() as f:
            for row in csv.DictReader(f, delimiter="\t"):
                cpu[rule] += float(row["cpu_time"])
                jobs[rule] += 1
    total = sum(cpu.values())
    for rule in sorted(cpu):
        print(f"{rule}: {jobs[rule]} jobs, {cpu[rule] / 60:.1f} CPU-minutes")
    print(
        f"total {total / 60:.1f} CPU-minutes: {total / 60 / args.cores:.1f} min on "
        f"{args.cores} idle cores"
    )
    if args.update_readme and args.name:
        line = (
            f"- **{args.name}** ({args.describe}): {total / 60 / args.cores:.0f} min on "
            f"{args.cores} idle cores ({total / 60:.0f} CPU-minutes of {sum(jobs.values())} "
            f"jobs, from the run's own benchmark files, on a {args.cores}-core "
            f"{platform.machine()} machine; measured {date.today().isoformat()} by "
            "`benchmarks/study_cpu.py`)"
        )
        update_readme(args.name, line)
        print(line)


if __name__ == "__main__":
    main()
