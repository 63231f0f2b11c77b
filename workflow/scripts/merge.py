"""Merge all packings of a scenario into results/{scenario}/contacts.nc."""

import sys

from granstudy.analysis import merge_files
from granstudy.dataset import write_netcdf

with open(snakemake.log[0], "w") as log:
    sys.stderr = log
    merged = merge_files(snakemake.input)
    write_netcdf(merged, snakemake.output[0], compress=True)
    print(f"merged {len(snakemake.input)} packings into {snakemake.output[0]}", file=log)
