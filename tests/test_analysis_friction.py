"""The study's quantities with friction (issue #18, item 4; docs/quantities.md#friction).

Known answers from hand-built frictional contact lists (tests/friction_factories.py),
then real frictional packings through the whole analysis.  That frictionless outputs
stay as they were is tests/test_analysis_frictionless_unchanged.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import granstudy.config as gconfig
from factories import real_packing
from friction_factories import (
    SMALL_FRICTIONAL,
    frictionless,
    hand_frictional,
    real_frictional,
)
from granstudy.analysis import (
    AnalysisParams,
    annotate_packing,
    comparison_table,
    compute_stats,
    merge_packings,
    protocol_comparison,
)
from granstudy.analysis.errors import AnalysisError
from granstudy.analysis.friction import contact_numbers, is_frictional, mobilisation
from granstudy.analysis.friction_stats import FRICTION_VARIABLES
from granstudy.analysis.shifts import FRICTION_QUANTITIES, Layout
from granstudy.analysis.stats import STATS_INPUTS
from granstudy.analysis.summary import FRICTION_TESTED, summary_table, sweep_summary
from granstudy.dataset import DatasetError, open_merged, write_netcdf
from granstudy.metadata import VARIABLES
from granstudy.params import Friction, G

#: Ranges of the hand-built arrangements (about 2.5 d high): 4 bins, so that a
#: histogram is a few counts.
HAND = AnalysisParams(
    bulk=(1.0, 3.0),
    near_bottom=(0.6, 0.9),
    bulk_slices=1,
    bins=4,
    w_max=4.0,
    bootstrap_samples=10,
    scatter_points=5,
)
#: Ranges that fit the small real packings.
SMALL = AnalysisParams(
    bulk=(2.0, 6.0),
    near_bottom=(1.0, 2.0),
    bulk_slices=2,
    bins=20,
    bootstrap_samples=60,
    scatter_points=50,
    permutations=199,
)


# --------------------------------------------------------------------------- hand-built


def pressed_from_above():
    """Disk 0 on the bottom, disks 1 and 2 above it along n = (+-0.6, 0.8).

    Disk 1's force on 0 is -(fn n + ft t) with fn = 1, ft = -1.6, t = (-0.8, 0.6): its
    tangential part turns it upward, +0.16 (mu = 2 allows |ft| = 1.6).  Disk 2 presses
    0 with 0.68 downward; its contact is listed as (a = 0, b = 2), the other order:
    n from 2 to 0 is (0.6, -0.8), t = (0.8, 0.6), fn = 1, ft = 0.2 give (0.76, -0.68).
    """
    d = 0.99
    x = [4.0, 4.0 + 0.6 * d, 4.0 - 0.6 * d]
    z = [0.49, 0.49 + 0.8 * d, 0.49 + 0.8 * d]
    contacts = [(0, -1, 3.0, 0.3, 0), (1, 0, 1.0, -1.6, 0), (0, 2, 1.0, 0.2, 0)]
    return hand_frictional(x, z, 0.5, contacts, mu=2.0)


def test_a_force_from_above_that_points_up_enters_w_but_not_n_c():
    ds = pressed_from_above()
    fz = ds["fz"].values
    np.testing.assert_allclose(fz[1:], [-0.16, -0.68], atol=1e-12)  # on a: 1 and 0
    q = annotate_packing(ds)
    m = ds["mass"].values
    # W: the signed vertical components of the total forces from above, tangential parts in
    np.testing.assert_allclose(q["weight"].values, [m[0] * G - 0.16 + 0.68, m[1], m[2]])
    assert list(q["n_c"].values) == [1, 0, 0]  # disk 1 lifts disk 0: it does not press
    # without the frictional variables the same geometry counts both disks above
    plain = annotate_packing(frictionless(ds))
    assert list(plain["n_c"].values) == [2, 0, 0]
    np.testing.assert_array_equal(plain["weight"].values, q["weight"].values)


def test_phi_is_the_line_of_centres_with_friction():
    ds = pressed_from_above()
    q = annotate_packing(ds)
    phi = np.arctan2(0.8, 0.6)
    np.testing.assert_allclose(q["angle"].values, [np.pi / 2, phi, np.pi - phi], atol=1e-12)
    # the force itself points elsewhere: phi read off it (frictionless reading) differs
    plain = annotate_packing(frictionless(ds))
    assert abs(float(plain["angle"].values[1]) - phi) > 1.0


def test_n_c_and_w_need_no_friction_variables_for_a_frictionless_force():
    """A frictionless force from above always points down: the rule changes nothing."""
    ds = pressed_from_above()
    ds["ft"].values[:] = 0.0  # the total force is fn n alone: n (0, 1), (0.6, 0.8), (0.6, -0.8)
    ds["fx"].values[:] = np.array([0.0, 0.6, 0.6]) * ds["fn"].values
    ds["fz"].values[:] = np.array([1.0, 0.8, -0.8]) * ds["fn"].values
    q, plain = annotate_packing(ds), annotate_packing(frictionless(ds))
    np.testing.assert_array_equal(q["n_c"].values, plain["n_c"].values)
    np.testing.assert_array_equal(q["weight"].values, plain["weight"].values)
    np.testing.assert_allclose(q["angle"].values, plain["angle"].values, atol=1e-15)


def chain():
    """A and B on the bottom, touching; C on A; D on C: C and D are rattlers (recursively).

    Mobilisations (mu = 0.5, bottom mu = 0.4): bottom A 0.2 / 0.8 = 0.25, bottom B 1
    (sliding), B-A 0.1, C-A 0.3, D-C 1 (sliding).
    """
    x = [4.0, 4.99, 4.0, 4.0]
    z = [0.49, 0.49, 1.48, 2.47]
    contacts = [
        (0, -1, 2.0, 0.2, 0),
        (1, -1, 2.0, -0.8, 1),
        (1, 0, 1.0, 0.05, 0),
        (2, 0, 1.0, -0.15, 0),
        (3, 2, 1.0, 0.5, 1),
    ]
    return hand_frictional(x, z, 0.5, contacts, mu=0.5, bottom_mu=0.4)


def test_rattlers_are_found_recursively_and_the_bottom_is_a_partner():
    z, rattler = contact_numbers(chain())
    # D has one contact; without D, C has one: both rattlers; A keeps the bottom and B
    assert list(rattler) == [False, False, True, True]
    assert list(z[:2]) == [2, 2]


def test_mobilisation_uses_the_bottom_coefficient_on_bottom_contacts():
    np.testing.assert_allclose(mobilisation(chain()), [0.25, 1.0, 0.1, 0.3, 1.0], rtol=1e-12)
    ds = chain()
    ds.attrs["friction_bottom_mu"] = 0.0  # no friction on the bottom: undefined there
    m = mobilisation(ds)
    assert np.isnan(m[:2]).all() and np.isfinite(m[2:]).all()


@pytest.fixture(scope="module")
def chain_stats():
    return compute_stats(chain(), HAND)


def test_region_stats_of_the_chain(chain_stats):
    st = chain_stats
    layer, bulk = st.sel(region="bottom_layer"), st.sel(region="bulk")
    assert int(layer["region_count"]) == 2 and int(bulk["region_count"]) == 2
    assert float(layer["coordination_number"]) == 2.0
    assert float(layer["rattler_fraction"]) == 0.0 and float(bulk["rattler_fraction"]) == 1.0
    assert np.isnan(float(bulk["coordination_number"]))  # all rattlers
    # contacts of a region: either end in it (the bottom contacts belong to their disk)
    assert int(layer["region_contact_count"]) == 4 and int(bulk["region_contact_count"]) == 2
    assert float(layer["sliding_fraction"]) == 0.25 and float(bulk["sliding_fraction"]) == 0.5
    assert float(layer["mean_mobilisation"]) == pytest.approx((0.25 + 1 + 0.1 + 0.3) / 4)
    # bins of width 1/4 on [0, 1]: density = count / (4 contacts x 1/4); 1 in the last bin
    np.testing.assert_allclose(layer["p_mobilisation"].values, [1, 2, 0, 1])
    np.testing.assert_allclose(bulk["p_mobilisation"].values, [0, 2, 0, 2])
    # f_n = fn / <fn> = (2, 2, 1, 1) / 1.5 on bins of width 1
    assert float(layer["mean_fn"]) == 1.5
    np.testing.assert_allclose(layer["p_fn"].values, [0.5, 0.5, 0, 0])
    f_abs = np.hypot([2.0, 2.0, 1.0, 1.0], [0.2, 0.8, 0.05, 0.15])
    assert float(layer["mean_f_abs"]) == pytest.approx(f_abs.mean())
    counts = np.histogram(f_abs / f_abs.mean(), bins=[0, 1, 2, 3, 4])[0]
    np.testing.assert_allclose(layer["p_f_abs"].values, counts / 4)
    # one realization: the per-realization counts are the totals, the errors undefined
    assert list(layer["rattler_count_realization"].values) == [0]
    assert list(bulk["rattler_count_realization"].values) == [2]
    assert list(layer["contact_number_sum_realization"].values) == [4]
    assert list(layer["sliding_count_realization"].values) == [1]
    assert np.isnan(float(layer["sliding_fraction_error"]))
    assert st.attrs["rattler_min_contacts"] == 2
    assert st.attrs["friction_mu"] == 0.5 and st.attrs["friction_bottom_mu"] == 0.4


def test_a_partly_frictional_contact_list_is_refused():
    ds = chain().drop_vars("sliding")
    with pytest.raises(AnalysisError, match="lacks sliding"):
        is_frictional(ds)
    ds = chain()
    del ds.attrs["friction_mu"]
    with pytest.raises(AnalysisError, match="friction_mu"):
        mobilisation(ds)


# --------------------------------------------------------------------------- real packings


@pytest.fixture(scope="module")
def packings():
    return [real_frictional(seed) for seed in range(3)]


@pytest.fixture(scope="module")
def merged(packings):
    return merge_packings(packings)


@pytest.fixture(scope="module")
def stats(merged):
    return compute_stats(merged, SMALL)


def test_real_frictional_weights_balance_the_support_from_below(packings):
    """W_j = m_j g + the vertical load from above = the support from below (static)."""
    ds = packings[0]
    q = annotate_packing(ds)
    a, b, fz, z = ds["a"].values, ds["b"].values, ds["fz"].values, ds["z"].values
    up = np.zeros(z.size)
    np.add.at(up, a[b < 0], fz[b < 0])
    pair = b >= 0
    ap, bp, fp = a[pair], b[pair], fz[pair]
    np.add.at(up, ap[z[bp] < z[ap]], fp[z[bp] < z[ap]])
    np.add.at(up, bp[z[ap] < z[bp]], -fp[z[ap] < z[bp]])
    # the tangential parts matter: W from fn alone would not balance
    assert np.abs(ds["ft"].values).max() > 1e-3
    np.testing.assert_allclose(q["weight"].values, up, atol=1e-8 * ds["mass"].values.max())


def test_real_frictional_n_c_and_phi(packings):
    ds = packings[1]
    q = annotate_packing(ds)
    a, b, fz, z = ds["a"].values, ds["b"].values, ds["fz"].values, ds["z"].values
    layer = q["bottom_layer"].values.astype(bool)
    n_c = np.zeros(z.size, dtype=int)
    for c in np.flatnonzero(b >= 0):
        i, j = (a[c], b[c]) if z[a[c]] > z[b[c]] else (b[c], a[c])  # i above j
        if z[i] == z[j] or (layer[i] and layer[j]):
            continue
        down_on_j = fz[c] if a[c] == i else -fz[c]  # the force of i on j, -F_z
        n_c[j] += down_on_j > 0
    np.testing.assert_array_equal(q["n_c"].values, n_c)
    assert (q["n_c"].values <= annotate_packing(frictionless(ds))["n_c"].values).all()
    # phi: the direction of the line of centres (minimum image), not of the force
    pair = b >= 0
    width = float(ds.attrs["width"])
    x = ds["x"].values
    dx = (x[a] - x[np.where(pair, b, 0)] + width / 2) % width - width / 2
    dz = z[a] - z[np.where(pair, b, 0)]
    flip = dz < 0
    phi = np.arctan2(np.abs(dz), np.where(flip, -dx, dx))
    np.testing.assert_allclose(q["angle"].values[pair], phi[pair], atol=1e-9)
    np.testing.assert_allclose(q["angle"].values[~pair], np.pi / 2, atol=1e-9)  # flat bottom


def test_the_merge_carries_the_frictional_contacts(packings, merged, tmp_path):
    for v in ("fn", "ft", "sliding"):
        np.testing.assert_array_equal(
            merged[v].values, np.concatenate([p[v].values for p in packings])
        )
        assert merged[v].attrs["units"] == VARIABLES[v][0]
    assert merged.attrs["friction_mu"] == 0.5 and merged.attrs["friction_bottom_mu"] == 0.3
    assert merged.attrs["torque_lever_arm"] == "radius"
    path = tmp_path / "contacts.nc"
    write_netcdf(merged, path, compress=True)
    back = open_merged(path, STATS_INPUTS)
    assert {"fn", "ft", "sliding"} <= set(back.variables)
    assert back.attrs["friction_bottom_mu"] == 0.3
    frictionless_one = real_packing(0)
    frictionless_one.attrs["scenario_config"] = packings[0].attrs["scenario_config"]
    with pytest.raises(DatasetError, match="frictionless packing among the frictional"):
        merge_packings([packings[0], frictionless_one])


def test_real_frictional_stats_are_finite_and_in_range(merged, stats):
    st = stats
    for name in FRICTION_VARIABLES:
        assert name in st.variables, name
    for name in st.variables:
        assert st[name].attrs["units"] == VARIABLES[name][0], name
        assert st[name].attrs["long_name"], name
    for region in ("bulk", "bottom_layer"):
        one = st.sel(region=region)
        for name in FRICTION_VARIABLES:
            if name in ("coordination_number_error",) and float(one["rattler_fraction"]) == 1:
                continue
            assert np.isfinite(one[name].values).all(), (region, name)
        assert 0 <= float(one["sliding_fraction"]) <= 1
        assert 0 <= float(one["rattler_fraction"]) < 0.5
        assert 2 <= float(one["coordination_number"]) <= 6
        assert 0 <= float(one["mean_mobilisation"]) <= 1 + 1e-9
        width = 1.0 / SMALL.bins
        assert float(one["p_mobilisation"].sum()) * width == pytest.approx(1.0)
        assert 0.9 < float(one["p_fn"].sum()) * SMALL.w_max / SMALL.bins <= 1 + 1e-12
        assert float(one["coordination_number_error"]) > 0  # three packings: an error
    m = mobilisation(merged)
    assert np.nanmax(m) <= 1 + 1e-9 and np.isfinite(m).all()
    sliding = merged["sliding"].values.astype(bool)
    np.testing.assert_allclose(m[sliding], 1.0, atol=1e-9)  # sliding: at the limit
    assert (st["phi"].values >= 0).all() and np.isfinite(st["p_phi"].values).all()


def test_the_per_realization_counts_give_the_values(stats):
    """What the summaries resample: z and the sliding fraction, exactly, from the counts."""
    layout = Layout.of([stats], [str(r) for r in stats["region"].values], ["bulk"])
    assert layout.friction
    values = layout.unpack(layout.statistic(layout.pack(stats).sum(axis=0)[None])[0])
    for q in FRICTION_QUANTITIES:
        np.testing.assert_allclose(values[q], stats[q].values, rtol=1e-12)
    region_count = stats["nc_count_realization"].sum("n_c")
    held = region_count - stats["rattler_count_realization"]
    z = stats["contact_number_sum_realization"].sum("realization") / held.sum("realization")
    np.testing.assert_allclose(z.values, stats["coordination_number"].values, rtol=1e-12)


def test_a_frictionless_stats_has_no_frictional_variables():
    st = compute_stats(merge_packings([real_packing(s) for s in range(2)]), SMALL)
    assert not set(FRICTION_VARIABLES) & set(st.variables)
    assert "friction_mu" not in st.attrs


# --------------------------------------------------------------------------- summaries

MU_SWEEP = gconfig.sweeps(
    {
        "defaults": {"n_particles": 100, "width": 8.0},
        "scenarios": {"flat": {"realizations": 3}},
        "sweeps": {
            "mu": {
                "base": "flat",
                "seeds": {"first": 0, "count": 3},
                "axes": {"friction.mu": [0, 0.3, 0.5]},
            }
        },
    }
)["mu"]


@pytest.fixture(scope="module")
def mu_summary(stats):
    at_03 = dataclasses.replace(SMALL_FRICTIONAL, name="f03", friction=Friction(mu=0.3))
    points = MU_SWEEP.points()
    by_point = {
        points[0].name: compute_stats(merge_packings([real_packing(s) for s in range(3)]), SMALL),
        points[1].name: compute_stats(
            merge_packings([real_frictional(s, at_03) for s in range(3, 6)]), SMALL
        ),
        points[2].name: stats,
    }
    return sweep_summary(MU_SWEEP, by_point, SMALL), by_point


def test_a_sweep_over_mu_shows_z_and_the_sliding_fraction(mu_summary):
    summary, by_point = mu_summary
    points = MU_SWEEP.points()
    assert summary.attrs["friction_reference_point"] == points[1].name
    z = summary["coordination_number"].sel(region="bulk").values
    assert np.isnan(z[0]) and np.isfinite(z[1:]).all()  # mu = 0 has no z
    np.testing.assert_allclose(z[2], float(by_point[points[2].name]["coordination_number"][0]))
    for q in FRICTION_TESTED:
        shift = summary[f"{q}_shift"].sel(region="bulk").values
        p = summary[f"{q}_p_value"].sel(region="bulk").values
        assert np.isnan(shift[0]) and shift[1] == 0.0  # from the first frictional point
        np.testing.assert_allclose(
            shift[2],
            summary[q].sel(region="bulk").values[2] - summary[q].sel(region="bulk").values[1],
        )
        assert np.isnan(p[:2]).all() and 0 < p[2] <= 1
        assert summary[f"{q}_p_adjusted"].attrs["long_name"]
    # the other quantities keep the first point as their reference
    assert np.isfinite(summary["mean_nc_p_value"].sel(region="bulk").values[1:]).all()
    for name in summary.variables:
        assert summary[name].attrs["units"] and summary[name].attrs["long_name"], name
    text = summary_table(summary, MU_SWEEP)
    assert "| z | sliding |" in text and points[1].name in text


def test_the_protocol_comparison_of_frictional_scenarios_shows_z(mu_summary):
    _, by_point = mu_summary
    names = list(by_point)[1:]
    table = protocol_comparison({n: by_point[n] for n in names}, names[0], SMALL)
    quantities = list(table["quantity"].values)
    assert "z (bulk)" in quantities and "sliding fraction (bottom_layer)" in quantities
    z = table["comparison_value"].sel(quantity="z (bulk)").values
    np.testing.assert_allclose(z, [float(by_point[n]["coordination_number"][0]) for n in names])
    assert np.isfinite(table["comparison_p_value"].sel(quantity="z (bulk)").values[1])
    assert "z (bulk)" in comparison_table(table)


def test_figure_seven_is_drawn_from_a_sweep_over_mu(mu_summary, tmp_path):
    """Figure 7 from a real (small) sweep over mu: made, non-empty, byte-identical when redone."""
    from granstudy.figures import fig7

    summary, by_point = mu_summary
    points = [by_point[p.name] for p in MU_SWEEP.points()]
    files = []
    for k in range(2):
        pdf, png = tmp_path / f"fig7_{k}.pdf", tmp_path / f"fig7_{k}.png"
        fig7.make(points, [summary], 0.5, pdf=str(pdf), png=str(png))
        files.append((pdf.read_bytes(), png.read_bytes()))
    assert all(len(b) > 10_000 for b in files[0])
    assert files[0] == files[1]
    with pytest.raises(ValueError, match="figure 7 needs"):
        fig7.make([], [summary], 0.5, pdf=str(tmp_path / "x.pdf"), png=str(tmp_path / "x.png"))
