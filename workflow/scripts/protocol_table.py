"""Protocol sensitivity: the reference protocol (first scenario) against slower ones."""

import sys
from pathlib import Path

import xarray as xr

from granstudy.analysis import comparison_table, protocol_comparison

with open(snakemake.log[0], "w") as log:
    sys.stderr = log
    names = snakemake.params.names
    stats = {name: xr.load_dataset(path) for name, path in zip(names, snakemake.input)}
    Path(snakemake.output[0]).write_text(comparison_table(protocol_comparison(stats, reference=names[0])))
