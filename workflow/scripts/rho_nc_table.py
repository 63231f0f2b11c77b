"""The rho_nc table of every scenario of the study, written by the workflow."""

import sys
from pathlib import Path

import xarray as xr

from granstudy.analysis import rho_nc_table

with open(snakemake.log[0], "w") as log:
    sys.stderr = log
    stats = {name: xr.load_dataset(path) for name, path in zip(snakemake.params.names, snakemake.input)}
    Path(snakemake.output[0]).write_text(rho_nc_table(stats))
