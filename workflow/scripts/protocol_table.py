"""Protocol sensitivity: the reference protocol (first scenario) against slower ones."""

import sys
from pathlib import Path

import xarray as xr

from granstudy.analysis import protocol_comparison_markdown

with open(snakemake.log[0], "w") as log:
    sys.stderr = log
    names = snakemake.params.names
    stats = {name: xr.load_dataset(path) for name, path in zip(names, snakemake.input)}
    Path(snakemake.output[0]).write_text(protocol_comparison_markdown(stats, reference=names[0]))
