"""Write one scenario's physics as a stand-alone config file for `granstudy simulate`."""

import yaml

from granstudy.config import packing_entry

with open(snakemake.log[0], "w") as log, open(snakemake.output[0], "w") as out:
    name = snakemake.wildcards.scenario
    yaml.safe_dump({"scenarios": {name: packing_entry(snakemake.config, name)}}, out, sort_keys=True)
    print(f"wrote the parameters of {name} to {snakemake.output[0]}", file=log)
