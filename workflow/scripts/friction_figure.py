"""Draw figure 7 (friction) from the friction sweep's stats.nc and the sweeps' summaries."""

import sys

import matplotlib

matplotlib.use("agg")

import xarray as xr

# The log stays open to the end, so that the traceback of a failure lands in it.
sys.stderr = log = open(snakemake.log[0], "w")
from granstudy.figures import fig7  # noqa: E402

points = [xr.load_dataset(p) for p in snakemake.input.points]
summaries = [xr.load_dataset(p) for p in snakemake.input.summaries]
fig7.make(
    points, summaries, snakemake.params.compared, pdf=snakemake.output.pdf, png=snakemake.output.png
)
print(f"drew {snakemake.output.pdf} and {snakemake.output.png}", file=log)
