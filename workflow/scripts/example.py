"""One packing with weights, n_c and contact classes, for the figures that draw a packing."""

import sys

from granstudy.analysis import annotate_packing
from granstudy.dataset import open_packing, write_netcdf

with open(snakemake.log[0], "w") as log:
    sys.stderr = log
    write_netcdf(annotate_packing(open_packing(snakemake.input[0])), snakemake.output[0])
