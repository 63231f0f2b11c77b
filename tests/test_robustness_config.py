"""A bad configuration is refused by the workflow at start-up, before any job runs.

The Python layer (granstudy.config) is tested field by field in test_config.py and
test_cli.py; here the whole `snakemake` command line is: it must exit non-zero,
name the field and what is allowed, and create no results/ directory.  The
duplicate-key check reads the files given with --configfile (snakemake merges them
into one dict, which no longer shows a repeated key), so those cases pass the YAML
as files, one of them as the second of two --configfile files.

Every case is one snakemake start-up (a few seconds); they run side by side.
"""

from __future__ import annotations

import subprocess
import textwrap
from pathlib import Path

import pytest

from snake import SNAKEMAKE, wait_all

GOOD = """
defaults:
  n_particles: 120
  width: 8.0
scenarios:
  s:
    realizations: 2
"""

#: case -> (config file texts, what the message must contain)
BAD = {
    "typo key": (
        ["scenarios:\n  s: {realizations: 2, n_particle: 120}\n"],
        ["scenarios.s: unknown key(s) 'n_particle'", "allowed keys:", "n_particles"],
    ),
    "typo in protocol": (
        ["scenarios:\n  s:\n    protocol: {max_quench_step: 10}\n"],
        ["scenarios.s.protocol: unknown key(s) 'max_quench_step'", "max_quench_steps"],
    ),
    "inverted radius range": (
        ["scenarios:\n  s:\n    radius: {min: 0.6, max: 0.4}\n"],
        ["scenarios.s.radius: inverted range: min 0.6 > max 0.4"],
    ),
    "unsafe scenario name": (
        ["scenarios:\n  ../up: {realizations: 1}\n"],
        ["scenarios: scenario name '../up' is not a safe file-name component", "letters, digits"],
    ),
    "zero realizations": (
        ["scenarios:\n  s: {realizations: 0}\n"],
        ["scenarios.s.realizations: 0 is less than the minimum of 1"],
    ),
    "duplicate scenario key": (
        ["scenarios:\n  s: {realizations: 1}\n  s: {realizations: 2}\n"],
        ["dup0.yaml: duplicate key 's' (line 3)", "may appear once"],
    ),
    "duplicate key in the second --configfile": (
        [GOOD, "scenarios:\n  t:\n    width: 8.0\n    width: 12.0\n"],
        ["dup1.yaml: duplicate key 'width' (line 4)"],
    ),
    "unknown bottom shape": (
        ["scenarios:\n  s:\n    bottom: {shape: wavy}\n"],
        ["scenarios.s.bottom.shape: 'wavy' is not one of ['flat', 'arcs']"],
    ),
    "negative friction coefficient": (
        ["scenarios:\n  s:\n    friction: {mu: -0.5}\n"],
        ["scenarios.s.friction.mu: -0.5 is less than the minimum of 0"],
    ),
    "non-finite friction coefficient in the defaults": (
        ["defaults:\n  friction: {mu: .nan}\nscenarios:\n  s: {}\n"],
        ["scenarios.s.friction.mu: must be a finite number >= 0 (0: frictionless), got nan"],
    ),
}


def start(workdir: Path, files: list[str], *args: str) -> subprocess.Popen:
    cmd = SNAKEMAKE + [
        "--directory",
        str(workdir),
        "--configfile",
        *files,
        "--replace-workflow-config",
        "--cores",
        "1",
        *args,
    ]
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=workdir
    )


@pytest.fixture(scope="module")
def refusals(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    """Every bad case run through `snakemake` (no dry run), and the good control
    (a dry run), all at once."""
    running = {}
    for i, (case, (texts, _)) in enumerate(BAD.items()):
        workdir = tmp_path_factory.mktemp(f"bad{i}")
        files = []
        for j, text in enumerate(texts):
            path = workdir / f"{'dup' if 'duplicate' in case else 'config'}{j}.yaml"
            path.write_text(textwrap.dedent(text))
            files.append(str(path))
        running[case] = (start(workdir, files), workdir)
    workdir = tmp_path_factory.mktemp("good")
    (workdir / "good.yaml").write_text(textwrap.dedent(GOOD))
    running["good"] = (
        start(workdir, [str(workdir / "good.yaml")], "-n", "results/s/stats.nc"),
        workdir,
    )
    return wait_all(running, timeout=300)


@pytest.mark.parametrize("case", BAD)
def test_bad_config_is_refused_before_any_job(refusals, case):
    proc, workdir = refusals[case]
    assert proc.returncode != 0, proc.stdout[-3000:]
    for part in BAD[case][1]:
        assert part in proc.stdout, f"{part!r} not in:\n{proc.stdout[-3000:]}"
    assert "Building DAG" not in proc.stdout, "the workflow got past its configuration checks"
    assert not (workdir / "results").exists(), "a job ran (results/ was created)"


def test_a_good_config_passes_the_same_checks(refusals):
    """The control: the same command line with a good file plans its jobs."""
    proc, workdir = refusals["good"]
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert "simulate_s_0" in proc.stdout
    assert not (workdir / "results").exists()
