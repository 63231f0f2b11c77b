"""Frictionless packing files as the code before friction wrote them: the reference.

Friction must leave a frictionless packing's file as it was (docs/data.md#friction):
the same variables, types, attributes and values.  ``tests/data/frictionless_files.json``
holds the content of the files of :func:`reference_packings`, written by the code of
the commit before friction (e626824) with::

    PYTHONPATH=<that checkout>/src python tests/frictionless_reference.py \\
        tests/data/frictionless_files.json

and test_friction_data.py writes the same packings with the current code and
compares.  This module uses only what that commit has, so that it runs there.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import netCDF4
import numpy as np

from factories import SMALL_CURVED, column, hand_packing, rest_height
from granstudy.dataset import write_packing
from granstudy.geometry import BottomProfile

#: Where the reference content is kept.
REFERENCE = Path(__file__).parent / "data" / "frictionless_files.json"


def reference_packings() -> dict:
    """name -> Packing: a column of three disks on the flat bottom, a disk in a valley."""
    x, z, r = column(3, x0=4.0)
    flat = hand_packing(x, z, r, 8.0, name="reference_flat", seed=3)
    sc = SMALL_CURVED
    profile = BottomProfile.from_bottom(sc.bottom, sc.width)
    z_valley = rest_height(profile, 9.0, 0.5, 1.0)  # the valley's floor, x = 9
    arcs = hand_packing([9.0], [z_valley], 0.5, sc.width, sc.bottom, name="reference_arcs", seed=4)
    return {"flat": flat, "arcs": arcs}


def _text(value) -> str:
    """A value as exact text: repr of a Python scalar (floats round-trip, NaN compares)."""
    return repr(value.item() if isinstance(value, np.generic) else value)


def file_content(path: str | Path) -> dict:
    """Everything a packing file holds but its ``granstudy_version``, as JSON-able text.

    The data model, the dimensions, each variable's type, dimensions, attributes and
    values, and the global attributes with their types, in file order.
    """
    with netCDF4.Dataset(path) as nc:
        nc.set_auto_mask(False)
        variables = {
            name: {
                "dtype": str(v.dtype),
                "dims": list(v.dimensions),
                "attrs": {k: _text(v.getncattr(k)) for k in v.ncattrs()},
                "values": [_text(e) for e in np.asarray(v[:]).ravel()],
            }
            for name, v in nc.variables.items()
        }
        attrs = [
            [k, type(nc.getncattr(k)).__name__, _text(nc.getncattr(k))]
            for k in nc.ncattrs()
            if k != "granstudy_version"
        ]
        dims = {name: len(d) for name, d in nc.dimensions.items()}
        return {
            "format": nc.data_model,
            "dims": dims,
            "variables": variables,
            "variable_order": list(nc.variables),
            "attrs": attrs,
        }


def written_content(packing) -> dict:
    """:func:`file_content` of the file write_packing writes for ``packing``."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "packing.nc"
        write_packing(packing, path)
        return file_content(path)


if __name__ == "__main__":
    content = {name: written_content(p) for name, p in reference_packings().items()}
    Path(sys.argv[1]).write_text(json.dumps(content, indent=1, sort_keys=True) + "\n")
