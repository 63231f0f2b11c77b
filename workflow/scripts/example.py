"""One packing with weights, n_c and contact classes, for the figures that draw a packing."""

import sys

from granstudy.analysis import annotate_packing
from granstudy.dataset import open_packing, write_netcdf

# The log stays open to the end, so that the traceback of a failure lands in it.
sys.stderr = log = open(snakemake.log[0], "w")
write_netcdf(annotate_packing(open_packing(snakemake.input[0])), snakemake.output[0])
print(f"wrote {snakemake.output[0]}", file=log)
