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
EXPERIMENTS = config.get("experiments", {})


def _figure_scenarios():
    """Figure name -> the scenarios it shows, for the figures the config can make."""
    figures = {}
    if "polydisperse" in FIGURES:
        figures.update({f: [FIGURES["polydisperse"]] for f in ("fig1", "fig2", "fig3")})
    if {"weakpoly_flat", "weakpoly_curved"} <= set(FIGURES):
        figures["fig4"] = [FIGURES["weakpoly_flat"], FIGURES["weakpoly_curved"]]
    if EXPERIMENTS.get("boundaries"):
        figures["fig5"] = EXPERIMENTS["boundaries"]
    if EXPERIMENTS.get("hardness"):
        figures["fig6"] = EXPERIMENTS["hardness"]
    return figures


FIGURE_SCENARIOS = _figure_scenarios()
STUDY_FIGURES = [f for f in FIGURE_SCENARIOS if f in ("fig1", "fig2", "fig3", "fig4")]
EXPERIMENT_FIGURES = [f for f in FIGURE_SCENARIOS if f in ("fig5", "fig6")]
#: rho_nc tables: name -> scenarios
TABLES = {"rho_nc": STUDY}
if EXPERIMENTS:
    TABLES["rho_nc_experiments"] = list(dict.fromkeys(sum(EXPERIMENTS.values(), [])))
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


def figure_files(figures):
    return [f"results/figures/{fig}.{ext}" for fig in figures for ext in ("pdf", "png")]


def get_final_targets():
    """What `snakemake` with no target makes: every figure and the rho_nc table of the study."""
    return figure_files(STUDY_FIGURES) + ["results/tables/rho_nc.md"] + get_stats(STUDY)


def get_experiment_targets():
    """What `snakemake experiments` makes: the boundary and hardness figures and their table."""
    tables = ["results/tables/rho_nc_experiments.md"] if EXPERIMENTS else []
    return figure_files(EXPERIMENT_FIGURES) + tables


def figure_inputs(fig):
    """stats.nc and example.nc of the scenarios a figure shows."""

    def inputs(wildcards):
        names = FIGURE_SCENARIOS[fig]
        return {
            "stats": get_stats(names),
            "example": [f"results/{n}/example.nc" for n in names],
        }

    return inputs
