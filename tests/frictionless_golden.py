"""The frictionless outputs that friction (issue #18) must leave as they are, and their goldens.

:func:`outputs` builds, from hand-made frictionless packings (numpy alone: no engine, so
the same on every machine), every analysis output a frictionless study writes: the
statistics of a flat and of an arcs scenario, a sweep summary with its Markdown, a
protocol comparison with its Markdown, and a rho_nc table.  ``tests/data/frictionless/``
holds these outputs as the analysis made them before frictional quantities existed
(commit 5a9ccdd); ``test_analysis_friction.py`` compares today's with them.

Regenerate the goldens only from a commit whose frictionless outputs are the reference
(never from a tree under test)::

    BASE=$(mktemp -d) && git archive 5a9ccdd src | tar -x -C "$BASE"
    PYTHONPATH="$BASE/src:tests" python tests/frictionless_golden.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

import granstudy.config as gconfig
from factories import packing_dataset, synthetic_stats
from granstudy.analysis import (
    AnalysisParams,
    comparison_table,
    compute_stats,
    merge_packings,
    protocol_comparison,
    rho_nc_table,
)
from granstudy.analysis.summary import summary_table, sweep_summary
from granstudy.params import Bottom

GOLDEN = Path(__file__).parent / "data" / "frictionless"
#: Ranges that fit the hand-made packings (about 8 d high).
PARAMS = AnalysisParams(
    bulk=(2.0, 6.0),
    near_bottom=(1.0, 2.0),
    bulk_slices=2,
    bins=12,
    bootstrap_samples=30,
    scatter_points=20,
    permutations=199,
)
CONFIG = {
    "defaults": {"n_particles": 100, "width": 8.0, "radius": {"min": 0.4, "max": 0.6}},
    "scenarios": {"flat": {"realizations": 4}},
    "sweeps": {
        "two": {
            "base": "flat",
            "seeds": {"first": 0, "count": 4},
            "axes": {"bottom.stiffness_ratio": [1, 10]},
        }
    },
}
SWEEP = gconfig.sweeps(CONFIG)["two"]


def jammed_rows(seed: int, width: float = 8.0, rows: int = 8) -> tuple:
    """Rows of overlapping polydisperse disks, jittered: (x, z, radius), seeded.

    Not static (the forces do not balance), which the goldens do not need: they fix what
    the analysis makes of a contact list, whatever made it.
    """
    rng = np.random.default_rng(seed)
    per_row = int(width / 0.9)
    x, z, r = [], [], []
    for q in range(rows):
        radius = rng.uniform(0.4, 0.6, per_row)
        x.append(
            (np.arange(per_row) + 0.5 * (q % 2)) * width / per_row + rng.normal(0, 0.05, per_row)
        )
        z.append(0.45 + 0.82 * q + rng.normal(0, 0.04, per_row))
        r.append(radius)
    return np.concatenate(x), np.concatenate(z), np.concatenate(r)


def packings(bottom: Bottom, name: str, seeds) -> list[xr.Dataset]:
    """Frictionless hand-made packings of one scenario, one per seed (force_tol: any)."""
    out = []
    for seed in seeds:
        x, z, r = jammed_rows(seed)
        out.append(
            packing_dataset(x, z, r, 8.0, bottom=bottom, name=name, seed=seed, force_tol=1e9)
        )
    for ds in out:  # one scenario: the radii drawn differ, the scenario does not
        ds.attrs["scenario_config"] = out[0].attrs["scenario_config"]
    return out


def outputs() -> tuple[dict[str, xr.Dataset], dict[str, str]]:
    """(netCDF outputs by file name, text outputs by file name) of the frictionless fixtures."""
    flat = compute_stats(merge_packings(packings(Bottom(), "flat", range(4))), PARAMS)
    arcs = compute_stats(
        merge_packings(packings(Bottom("arcs", arc_radius=4.0), "arcs", range(10, 14))), PARAMS
    )
    other = compute_stats(merge_packings(packings(Bottom(), "flat", range(4, 8))), PARAMS)
    points = SWEEP.points()
    summary = sweep_summary(SWEEP, {points[0].name: flat, points[1].name: other}, PARAMS)
    rng = np.random.default_rng(5)
    synthetic = [
        synthetic_stats(rng, np.arange(4), params=PARAMS),
        synthetic_stats(rng, np.arange(4, 8), p_bottom=(0.2, 0.7, 0.1), params=PARAMS),
    ]
    synthetic_summary = sweep_summary(SWEEP, {p.name: s for p, s in zip(points, synthetic)}, PARAMS)
    comparison = protocol_comparison({"flat": flat, "other": other}, "flat", PARAMS)
    nc = {
        "stats_flat.nc": flat,
        "stats_arcs.nc": arcs,
        "summary.nc": summary,
        "summary_synthetic.nc": synthetic_summary,
        "comparison.nc": comparison,
    }
    text = {
        "summary.md": summary_table(summary, SWEEP),
        "summary_synthetic.md": summary_table(synthetic_summary, SWEEP),
        "comparison.md": comparison_table(comparison),
        "rho_nc.md": rho_nc_table({"flat": flat, "arcs": arcs}),
    }
    return nc, text


def write() -> None:
    """Write the goldens (see the module doc: from the reference commit only)."""
    GOLDEN.mkdir(parents=True, exist_ok=True)
    nc, text = outputs()
    for name, ds in nc.items():
        ds.to_netcdf(GOLDEN / name)
    for name, value in text.items():
        (GOLDEN / name).write_text(value)


if __name__ == "__main__":
    write()
