"""Time and peak memory of the analysis at the study's scale: merge and compute_stats.

Makes ``--n-files`` packing files (default 1100, the polydisperse scenario's
realizations) in a temporary directory by copying a few real packings of the
full-size scenario (N = 1180, W = 24) under distinct seeds, then, in a fresh
child process, times :func:`granstudy.analysis.merge_files`, the write of the
merged file and :func:`granstudy.analysis.compute_stats`, printing the peak
resident memory (``resource.getrusage``) after each step.

    python benchmarks/bench_analysis.py                      # 1100 files, 4 distinct packings
    python benchmarks/bench_analysis.py --source 'results/polydisperse_flat/packings/*.nc'
"""

from __future__ import annotations

import argparse
import glob
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def peak_mib() -> float:
    """Peak resident memory of this process so far (MiB; ru_maxrss is KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def make_sources(n: int, workdir: Path) -> list[Path]:
    from granstudy.dataset import packing_to_dataset, write_netcdf
    from granstudy.packing import make_packing
    from granstudy.params import Scenario

    scenario = Scenario("bench_polydisperse", realizations=1100)  # the study's defaults
    paths = []
    for seed in range(n):
        tic = time.perf_counter()
        path = workdir / f"source_{seed}.nc"
        write_netcdf(packing_to_dataset(make_packing(scenario, seed)), path)
        print(f"  source packing {seed}: {time.perf_counter() - tic:.1f} s", flush=True)
        paths.append(path)
    return paths


def make_copies(sources: list[Path], n_files: int, outdir: Path) -> list[Path]:
    import netCDF4

    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in range(n_files):
        path = outdir / f"{seed}.nc"
        shutil.copyfile(sources[seed % len(sources)], path)
        with netCDF4.Dataset(path, "a") as nc:
            nc.setncattr("seed", seed)
        paths.append(path)
    return paths


def measure(directory: str, out: str) -> None:
    """The child process: merge, write, compute_stats; print times and peaks."""
    from granstudy.analysis import compute_stats, merge_files
    from granstudy.dataset import write_netcdf

    paths = sorted(glob.glob(f"{directory}/*.nc"), key=lambda p: int(Path(p).stem))
    print(f"baseline after imports: peak RSS {peak_mib():.0f} MiB")
    tic = time.perf_counter()
    merged = merge_files(paths)
    t_merge = time.perf_counter() - tic
    print(f"merge_files({len(paths)} files): {t_merge:.2f} s, peak RSS {peak_mib():.0f} MiB; "
          f"merged {merged.sizes['particle']} particles, {merged.sizes['contact']} contacts, "
          f"{merged.nbytes / 2**20:.0f} MiB in memory")
    tic = time.perf_counter()
    write_netcdf(merged, out)
    print(f"write contacts.nc: {time.perf_counter() - tic:.2f} s, "
          f"{Path(out).stat().st_size / 2**20:.0f} MiB on disk, peak RSS {peak_mib():.0f} MiB")
    tic = time.perf_counter()
    stats = compute_stats(merged)
    t_stats = time.perf_counter() - tic
    print(f"compute_stats (defaults, 200 bootstrap resamples): {t_stats:.2f} s, "
          f"peak RSS {peak_mib():.0f} MiB; stats {stats.nbytes / 2**20:.1f} MiB")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n-files", type=int, default=1100)
    parser.add_argument("--n-sources", type=int, default=4,
                        help="distinct real packings to make when --source is not given")
    parser.add_argument("--source", help="glob of existing packing files to copy instead")
    parser.add_argument("--measure", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.measure:
        measure(args.measure, args.out)
        return 0
    with tempfile.TemporaryDirectory(prefix="granstudy-bench-") as tmp:
        tmp = Path(tmp)
        if args.source:
            sources = [Path(p) for p in sorted(glob.glob(args.source))]
            if not sources:
                print(f"no files match {args.source!r}", file=sys.stderr)
                return 2
        else:
            print(f"making {args.n_sources} full-size packings ...", flush=True)
            sources = make_sources(args.n_sources, tmp)
        tic = time.perf_counter()
        make_copies(sources, args.n_files, tmp / "packings")
        print(f"wrote {args.n_files} packing files in {time.perf_counter() - tic:.1f} s",
              flush=True)
        return subprocess.call([sys.executable, __file__, "--measure", str(tmp / "packings"),
                                "--out", str(tmp / "contacts.nc")])


if __name__ == "__main__":
    sys.exit(main())
