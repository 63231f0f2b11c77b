"""Friction (issue #18) leaves every frictionless output as it was: the goldens of
tests/data/frictionless (made by the analysis before frictional quantities existed,
tests/frictionless_golden.py) against today's outputs of the same frictionless packings."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from frictionless_golden import GOLDEN, outputs

#: Attributes that name the granstudy that made a file, not what it holds.
VERSIONED = {"granstudy_version", "packings_granstudy_version"}


@pytest.fixture(scope="module")
def today():
    return outputs()


def _same(name: str, got: xr.Dataset, want: xr.Dataset) -> None:
    assert sorted(got.variables) == sorted(want.variables), name
    assert dict(got.sizes) == dict(want.sizes), name
    got_attrs = {k: v for k, v in got.attrs.items() if k not in VERSIONED}
    want_attrs = {k: v for k, v in want.attrs.items() if k not in VERSIONED}
    assert got_attrs.keys() == want_attrs.keys(), name
    for key, value in want_attrs.items():
        np.testing.assert_array_equal(np.asarray(got_attrs[key]), np.asarray(value), err_msg=key)
    for v in want.variables:
        g, w = got[v], want[v]
        assert g.dims == w.dims, (name, v)
        assert g.attrs.get("units") == w.attrs.get("units"), (name, v)
        assert g.attrs.get("long_name") == w.attrs.get("long_name"), (name, v)
        if w.dtype.kind == "f":
            # the same numbers: to the last bits up to a reordered sum
            np.testing.assert_allclose(
                g.values, w.values, rtol=1e-12, atol=0, err_msg=f"{name}: {v}"
            )
        else:
            np.testing.assert_array_equal(g.values, w.values, err_msg=f"{name}: {v}")


def test_frictionless_netcdf_outputs_are_unchanged(today):
    nc, _ = today
    for name, ds in nc.items():
        # written and read back, as the workflow's files are
        with xr.open_dataset(GOLDEN / name) as want:
            _same(name, ds, want.load())


def test_frictionless_text_outputs_are_unchanged(today):
    _, text = today
    for name, value in text.items():
        assert value == (GOLDEN / name).read_text(), name
