"""Draw one figure of the study from analysis outputs (stats.nc, example.nc)."""

import importlib
import sys

import matplotlib

matplotlib.use("agg")

import xarray as xr  # noqa: E402

with open(snakemake.log[0], "w") as log:
    sys.stderr = log
    figure = importlib.import_module(f"granstudy.figures.{snakemake.params.figure}")
    stats = [xr.load_dataset(p) for p in snakemake.input.stats]
    examples = [xr.load_dataset(p) for p in snakemake.input.example]
    figure.make(stats, examples, pdf=snakemake.output.pdf, png=snakemake.output.png)
