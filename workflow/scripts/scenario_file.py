"""Write one scenario's physics as a stand-alone config file for `granstudy simulate`."""

import sys

import yaml

from granstudy.config import packing_entry
from granstudy.dataset import write_text

# The log stays open to the end, so that the traceback of a failure lands in it.
sys.stderr = log = open(snakemake.log[0], "w")
name = snakemake.wildcards.scenario
entry = packing_entry(snakemake.config, name)
write_text(yaml.safe_dump({"scenarios": {name: entry}}, sort_keys=True), snakemake.output[0])
print(f"wrote the parameters of {name} to {snakemake.output[0]}", file=log)
