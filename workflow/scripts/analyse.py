"""Reduce a merged scenario to its statistics, results/{scenario}/stats.nc."""

import sys

import xarray as xr

from granstudy.analysis import AnalysisParams, compute_stats
from granstudy.dataset import write_netcdf

with open(snakemake.log[0], "w") as log:
    sys.stderr = log
    params = AnalysisParams.from_config({"analysis": snakemake.params.analysis})
    with xr.open_dataset(snakemake.input[0]) as merged:
        stats = compute_stats(merged.load(), params)
    write_netcdf(stats, snakemake.output[0])
    print(f"wrote {snakemake.output[0]} with {params}", file=log)
