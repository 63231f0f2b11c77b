"""A rho_nc table of the given scenarios, written by the workflow."""

import sys

import xarray as xr

from granstudy.analysis import rho_nc_table
from granstudy.dataset import write_text

# The log stays open to the end, so that the traceback of a failure lands in it.
sys.stderr = log = open(snakemake.log[0], "w")
stats = {name: xr.load_dataset(path) for name, path in zip(snakemake.params.names, snakemake.input)}
write_text(rho_nc_table(stats), snakemake.output[0])
print(f"wrote {snakemake.output[0]}", file=log)
