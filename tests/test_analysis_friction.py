"""The study's quantities with friction (issue #18, item 4; docs/quantities.md#friction).

Known answers from hand-built frictional contact lists (tests/friction_factories.py),
then real frictional packings through the whole analysis.  That frictionless outputs
stay as they were is tests/test_analysis_frictionless_unchanged.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from friction_factories import (
    frictionless,
    hand_frictional,
    real_frictional,
)
from granstudy.analysis import (
    AnalysisParams,
    annotate_packing,
)
from granstudy.analysis.errors import AnalysisError
from granstudy.analysis.friction import contact_numbers, is_frictional, mobilisation
from granstudy.params import G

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
