# Configuration checks and the input functions of every stage.

import sys
from pathlib import Path

from snakemake.utils import validate

import granstudy.config as gconfig

# 1. duplicate keys (YAML loaders silently keep the last one), 2. the JSON schema,
# 3. the physics of every scenario: all before any job starts.
for _path in list(workflow.configfiles) + list(workflow.overwrite_configfiles or []):
    gconfig.load_yaml(_path)
validate(config, "../schemas/config.schema.yaml", set_default=False)
gconfig.validate(config)

#: The interpreter running snakemake runs the jobs too (a venv need not be activated).
GRANSTUDY = f"{sys.executable} -m granstudy"
ENV = "../envs/granstudy.yaml"
STUDY = config.get("study", list(config["scenarios"]))
FIGURES = config.get("figures", {})
BATCH_SIZE = config.get("workflow", {}).get("batch_size", 1)


def realizations(scenario):
    """Number of realizations (seeds 0 .. n-1) of a scenario."""
    return gconfig.scenario(config, scenario).realizations


def seed_batches(scenario):
    """Seeds of a scenario in fixed, aligned batches [k B, (k+1) B): adding seeds only adds batches at the end."""
    n = realizations(scenario)
    return [list(range(first, min(first + BATCH_SIZE, n))) for first in range(0, n, BATCH_SIZE)]


def packing_path(scenario, seed):
    return f"results/{scenario}/packings/{seed}.nc"


def packing_pattern(path):
    """The --output pattern of `granstudy simulate` that gives ``path`` for its seed."""
    return str(Path(path).with_name("{seed}.nc"))


def get_packings(wildcards):
    """All packings of a scenario (input of merge)."""
    n = realizations(wildcards.scenario)
    return [packing_path(wildcards.scenario, s) for s in range(n)]


def get_stats(names):
    return [f"results/{name}/stats.nc" for name in names]


def get_figure_targets():
    targets = []
    if {"polydisperse"} <= set(FIGURES):
        targets += [f"results/figures/fig{i}.{ext}" for i in (1, 2, 3) for ext in ("pdf", "png")]
    if {"weakpoly_flat", "weakpoly_curved"} <= set(FIGURES):
        targets += [f"results/figures/fig4.{ext}" for ext in ("pdf", "png")]
    return targets


def get_final_targets():
    """What `snakemake` with no target makes: every figure and the rho_nc table of the study."""
    return get_figure_targets() + ["results/tables/rho_nc.md"] + get_stats(STUDY)
