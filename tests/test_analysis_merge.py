"""Merging realizations (granstudy.analysis.merge)."""

import json

import numpy as np
import pytest

from factories import SMALL_CURVED, real_packing, with_seed
from granstudy.analysis import merge_files, merge_packings
from granstudy.dataset import DatasetError, write_netcdf
from granstudy.metadata import VARIABLES


@pytest.fixture
def files(tmp_path):
    """Three packing files of one scenario, written out of seed order."""
    paths = []
    for seed in (2, 0, 1):
        path = tmp_path / f"{seed}.nc"
        write_netcdf(real_packing(seed), path)
        paths.append(path)
    return paths


def test_merge_layout_and_global_indices(files):
    merged = merge_files(files)
    singles = [real_packing(s) for s in (0, 1, 2)]
    n = [s.sizes["particle"] for s in singles]
    c = [s.sizes["contact"] for s in singles]
    assert merged.sizes["realization"] == 3
    assert merged.sizes["particle"] == sum(n) and merged.sizes["contact"] == sum(c)
    assert list(merged["seed"].values) == [0, 1, 2]
    np.testing.assert_array_equal(merged["realization"].values, np.repeat([0, 1, 2], n))
    np.testing.assert_array_equal(merged["contact_realization"].values, np.repeat([0, 1, 2], c))
    offset = np.concatenate([[0], np.cumsum(n)[:-1]])
    for r, single in enumerate(singles):
        sel = merged["contact_realization"].values == r
        a, b = merged["a"].values[sel], merged["b"].values[sel]
        np.testing.assert_array_equal(a, single["a"].values + offset[r])
        np.testing.assert_array_equal(b, np.where(single["b"].values >= 0,
                                                  single["b"].values + offset[r], -1))
        for v in ("fx", "fz", "overlap", "arc"):
            np.testing.assert_array_equal(merged[v].values[sel], single[v].values)
        part = merged["realization"].values == r
        for v in ("x", "z", "radius", "mass", "h"):
            np.testing.assert_array_equal(merged[v].values[part], single[v].values)
        assert merged["max_residual"].values[r] == single.attrs["max_residual"]
    # every contact stays inside its realization
    a, b = merged["a"].values, merged["b"].values
    real = merged["realization"].values
    assert np.all(real[a] == merged["contact_realization"].values)
    assert np.all(real[b[b >= 0]] == merged["contact_realization"].values[b >= 0])
    attrs = merged.attrs
    assert attrs["n_realizations"] == 3 and attrs["scenario"] == "small_flat"
    for key in ("width", "n_particles", "stiffness", "deformation", "damping", "bottom",
                "force_tol", "granstudy_version", "scenario_config"):
        assert attrs[key] == singles[0].attrs[key]
    assert "seed" not in attrs and "max_residual" not in attrs
    for name in merged.variables:
        assert merged[name].attrs["units"] == VARIABLES[name][0]


def test_merge_packings_equals_merge_files(files):
    from_files = merge_files(files)
    in_memory = merge_packings([real_packing(s) for s in (1, 2, 0)])
    for name in from_files.variables:
        np.testing.assert_array_equal(from_files[name].values, in_memory[name].values)


def test_arcs_profile_is_copied():
    merged = merge_packings([real_packing(s, SMALL_CURVED) for s in (0, 1)])
    first = real_packing(0, SMALL_CURVED)
    assert merged.attrs["arc_radius"] == first.attrs["arc_radius"]
    for v in ("arc_x0", "arc_x1", "arc_curvature_radius", "arc_sense"):
        np.testing.assert_array_equal(merged[v].values, first[v].values)
        assert merged[v].dims == ("bottom_arc",)


def test_refuses_a_foreign_packing(files, tmp_path):
    foreign = tmp_path / "foreign.nc"
    write_netcdf(with_seed(real_packing(0, SMALL_CURVED), 7), foreign)
    with pytest.raises(DatasetError, match=r"foreign\.nc.*foreign packing"):
        merge_files(files + [foreign])


def test_refuses_a_changed_scenario_config(files, tmp_path):
    ds = with_seed(real_packing(0), 9)
    config = json.loads(ds.attrs["scenario_config"])
    config["material"]["damping"] = 5.0
    ds.attrs["scenario_config"] = json.dumps(config, sort_keys=True)
    odd = tmp_path / "odd.nc"
    write_netcdf(ds, odd)
    with pytest.raises(DatasetError, match=r"odd\.nc.*scenario_config differs"):
        merge_files(files + [odd])


def test_a_different_realizations_count_is_not_foreign(files, tmp_path):
    ds = with_seed(real_packing(0), 9)
    config = json.loads(ds.attrs["scenario_config"])
    config["realizations"] = 400
    ds.attrs["scenario_config"] = json.dumps(config, sort_keys=True)
    grown = tmp_path / "grown.nc"
    write_netcdf(ds, grown)
    assert merge_files(files + [grown]).sizes["realization"] == 4


def test_refuses_a_truncated_file(files, tmp_path):
    cut = tmp_path / "cut.nc"
    data = files[0].read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(DatasetError, match=r"cut\.nc"):
        merge_files(files + [cut])


def test_refuses_a_file_missing_a_variable(files, tmp_path):
    lacking = tmp_path / "lacking.nc"
    write_netcdf(with_seed(real_packing(0), 8).drop_vars("fz"), lacking)
    with pytest.raises(DatasetError, match=r"lacking\.nc.*'fz'"):
        merge_files(files + [lacking])


def test_refuses_a_file_missing_arc(files, tmp_path):
    lacking = tmp_path / "noarc.nc"
    write_netcdf(with_seed(real_packing(0), 8).drop_vars("arc"), lacking)
    with pytest.raises(DatasetError, match=r"noarc\.nc.*'arc'"):
        merge_files(files + [lacking])


def test_refuses_a_missing_file(files, tmp_path):
    with pytest.raises(DatasetError, match=r"absent\.nc: no such file"):
        merge_files(files + [tmp_path / "absent.nc"])


def test_refuses_an_unconverged_packing():
    ds = real_packing(3)
    ds.attrs["max_residual"] = 1.0
    with pytest.raises(DatasetError, match=r"packing #1 \(seed 3\).*unconverged"):
        merge_packings([real_packing(0), ds])


def test_refuses_a_repeated_seed(files):
    with pytest.raises(DatasetError, match="seed 0 also in"):
        merge_files(files + [files[1]])


def test_refuses_nothing():
    with pytest.raises(DatasetError, match="no packings"):
        merge_files([])
