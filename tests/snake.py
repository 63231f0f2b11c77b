"""What the workflow tests share: the repository, the tiny config and how to run Snakemake."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
TINY = REPO / "tests" / "data" / "tiny.yaml"
#: The Snakemake command of this repository's workflow (add --directory and targets).
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile")]


def wait_all(running: dict, timeout: float) -> dict:
    """Wait for ``{case: (Popen, workdir)}`` started side by side.

    Returns ``{case: (CompletedProcess with the merged output as stdout, workdir)}``.
    """
    done = {}
    for case, (proc, workdir) in running.items():
        out, _ = proc.communicate(timeout=timeout)
        done[case] = (subprocess.CompletedProcess(proc.args, proc.returncode, out), workdir)
    return done
