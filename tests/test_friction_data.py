"""The data contract of frictional packings and its checker (issue #18, item 3).

Frictional packings are built by hand with known answers, written, read back and
checked; then one quantity at a time is corrupted and the checker must say so.

- A pyramid: two disks on the flat bottom, apart, and a third resting on both at
  the angle theta from the horizontal.  Solved by hand: the top disk's torque
  balance makes the two upper contacts' ft opposite (mirror symmetry), a lower
  disk's torque balance makes its bottom contact's ft the opposite of its upper
  contact's, and its horizontal balance then gives ft (1 + sin theta) = fn cos theta;
  with the top disk's vertical balance, fn = m g / 2 exactly, whatever theta, and
  ft = fn cos theta / (1 + sin theta).  The bottom carries 3/2 m g under each lower
  disk.  At theta = 55 deg, |ft| / fn = 0.315 < mu = 0.5: every contact sticks.
- The same pyramid with mu = |ft| / fn of the upper contacts: they slide.
- One disk at the floor of a valley of an arcs bottom: ft = 0.

The frictionless files are checked against the content of the same packings'
files written by the code before friction (tests/frictionless_reference.py).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

import netCDF4
import numpy as np
import pytest
import xarray as xr

from factories import rest_height
from frictionless_reference import REFERENCE, file_content, reference_packings, written_content
from granstudy import check, cli
from granstudy.analysis import merge_packings
from granstudy.check import brute_force_pairs
from granstudy.dataset import (
    FRICTION_ATTRS,
    FRICTION_CONTACT_VARS,
    DatasetError,
    contract_problems,
    merged_problems,
    open_merged,
    open_packing,
    packing_to_dataset,
    write_netcdf,
    write_packing,
)
from granstudy.engine.records import ContactList, FrictionalContactList
from granstudy.geometry import BottomProfile
from granstudy.packing import Packing, RunLog, disk_mass
from granstudy.params import Bottom, G, Material, Scenario
from granstudy.statics import net_torques, static_residual, torque_residual

R = 0.5
THETA = np.radians(55.0)
#: |ft| / fn of the pyramid's upper contacts (see the module doc).
RATIO = np.cos(THETA) / (1 + np.sin(THETA))
STIFFNESS_RATIO = 2 / 7


class _FrictionStandIn(NamedTuple):
    """The fields of granstudy.params.Friction that the writer reads (until it lands)."""

    mu: float
    bottom_coefficient: float
    tangential_stiffness_ratio: float = STIFFNESS_RATIO
    tangential_damping_ratio: float = 0.5


class _WithFriction:
    """A Scenario with ``friction``, for as long as granstudy.params has no Friction."""

    def __init__(self, scenario: Scenario, friction: _FrictionStandIn) -> None:
        self._scenario = scenario
        self.friction = friction

    def __getattr__(self, name: str):
        return getattr(self._scenario, name)


def frictional(scenario: Scenario, mu: float, bottom_mu: float):
    """``scenario`` with friction coefficients mu (pairs) and bottom_mu."""
    try:
        from granstudy.params import Friction
    except ImportError:
        return _WithFriction(scenario, _FrictionStandIn(mu, bottom_mu))
    friction = Friction(mu=mu, bottom_mu=bottom_mu, tangential_stiffness_ratio=STIFFNESS_RATIO)
    return dataclasses.replace(scenario, friction=friction)


def frictional_packing(scenario, x, z, ft_of, mu, bottom_mu, sliding=None, angle=None) -> Packing:
    """A static frictional packing of equal disks (radius R) at (x, z), built by hand.

    The contacts are every overlap (brute force: the pairs i < j, then each disk's
    bottom contacts), fn Hertz of the overlap, n from the positions; ``ft_of(fn)``
    gives ft of every contact in that order, xi = -ft / (a k_t) its history.
    """
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    radius = np.full(x.size, R)
    mass = disk_mass(radius)
    profile = BottomProfile.from_bottom(scenario.bottom, scenario.width)
    k, k_bottom = scenario.material.stiffness, scenario.bottom_stiffness
    rows = []  # (a, b, overlap, arc, nx, nz, R_eff, k)
    for i, j, dx, dz, overlap in zip(*brute_force_pairs(x, z, radius, scenario.width)):
        d = np.hypot(dx, dz)
        rows.append((i, j, overlap, -1, dx / d, dz / d, R / 2, k))
    for p in range(x.size):
        for arc, overlap, nx, nz in profile.contacts(x[p], z[p], R):
            reff = float(profile.effective_radius(np.array(R), np.array(arc)))
            rows.append((p, -1, overlap, arc, nx, nz, reff, k_bottom))
    a, b, overlap, arc, nx, nz, reff, kc = (np.array(col) for col in zip(*rows))
    fn = kc * np.sqrt(reff) * overlap**1.5
    ft = np.asarray(ft_of(fn), dtype=float)
    xi = -ft / (np.sqrt(reff * overlap) * STIFFNESS_RATIO * kc)
    sliding = np.zeros(a.size, dtype=bool) if sliding is None else np.asarray(sliding)
    contacts = FrictionalContactList(
        a.astype(np.int64),
        b.astype(np.int64),
        fn * nx - ft * nz,  # fn n + ft t, t = (-n_z, n_x)
        fn * nz + ft * nx,
        overlap,
        arc.astype(np.int64),
        fn,
        ft,
        xi,
        sliding,
    )
    return Packing(
        frictional(scenario, mu, bottom_mu),
        0,
        profile,
        np.stack([x, z], axis=1),
        radius,
        mass,
        z - profile.height(x),
        contacts,
        static_residual(contacts, mass),
        RunLog(0.0, 0, 0, True, 0, 0.0, 0.0, 0.0, smallest_step=1e-3),
        angle=np.linspace(-1.0, 3.0, x.size) if angle is None else angle,
        max_torque_residual=torque_residual(contacts, mass, radius),
    )


def pyramid(slide: bool = False) -> Packing:
    """The pyramid of the module doc; ``slide``: mu at its upper contacts' |ft| / fn."""
    sc = Scenario(
        "friction_pyramid", n_particles=3, width=8.0, radius_min=R, radius_max=R,
        material=Material(deformation=1e-3),
    )  # fmt: skip
    m = float(disk_mass(np.array(R)))
    gap = 2 * R - (m * G / 2 / (sc.material.stiffness * np.sqrt(R / 2))) ** (2 / 3)
    z_low = R - (1.5 * m * G / (sc.bottom_stiffness * np.sqrt(R))) ** (2 / 3)
    x = [4.0, 4.0 - gap * np.cos(THETA), 4.0 + gap * np.cos(THETA)]
    z = [z_low + gap * np.sin(THETA), z_low, z_low]

    def ft_of(fn):  # contacts 0-1, 0-2, 1-bottom, 2-bottom
        return RATIO * np.array([fn[0], -fn[1], -fn[0], fn[1]])

    mu = RATIO if slide else 0.5
    return frictional_packing(sc, x, z, ft_of, mu, 0.5, sliding=[slide, slide, False, False])


def valley() -> Packing:
    """One disk at rest at the floor of the valley of an arcs bottom, ft = 0."""
    bottom = Bottom("arcs", arc_radius=6.0)
    sc = Scenario(
        "friction_valley", n_particles=1, width=12.0, radius_min=R, radius_max=R, bottom=bottom,
        material=Material(deformation=1e-3),
    )  # fmt: skip
    profile = BottomProfile.from_bottom(bottom, sc.width)
    z = rest_height(profile, 9.0, R, float(disk_mass(np.array(R))))
    return frictional_packing(sc, [9.0], [z], np.zeros_like, 0.3, 0.3)


BUILDS = {"pyramid": pyramid, "sliding pyramid": lambda: pyramid(slide=True), "valley": valley}


@pytest.fixture(scope="module")
def datasets():
    return {name: packing_to_dataset(build()) for name, build in BUILDS.items()}


# --------------------------------------------------------------------------- the hand solution


def test_the_pyramid_is_what_the_hand_solution_says():
    p = pyramid()
    c = p.contacts
    np.testing.assert_allclose(c.fn[:2], 0.5, rtol=1e-12)  # m g / 2, whatever theta
    np.testing.assert_allclose(c.fn[2:], 1.5, rtol=1e-12)
    np.testing.assert_allclose(c.ft, RATIO * np.array([0.5, -0.5, -0.5, 0.5]), rtol=1e-12)
    assert 0.3 < RATIO < 0.5 and not c.sliding.any()
    assert p.max_residual < 1e-12 and p.max_torque_residual < 1e-12
    assert p.pos[2, 0] - p.pos[1, 0] > 2 * R  # the lower disks apart


def test_torques_with_the_radius_as_lever_arm():
    """-r_a ft on a, -r_b ft on b, the bottom's only on a; counterclockwise positive."""
    a, b = np.array([0, 1]), np.array([1, -1])
    ft = np.array([1.0, 2.0])
    np.testing.assert_array_equal(net_torques(a, b, ft, np.array([0.5, 0.3])), [-0.5, -0.3 - 0.6])
    # a disk pushed to the right (+x) at its bottom point spins counterclockwise: the
    # bottom's n = +z, t = (-1, 0), so ft = -1 for a force +x
    assert net_torques(np.array([0]), np.array([-1]), np.array([-1.0]), np.array([0.5]))[0] > 0


def test_a_real_frictional_packing_passes_the_checker(tmp_path):
    """The engine's frictional packing, written and checked (once Friction is on the branch)."""
    from granstudy import params

    if not hasattr(params, "Friction"):
        pytest.skip("granstudy.params.Friction is not on this branch yet")
    from granstudy.packing import make_packing

    sc = Scenario("friction_small", n_particles=60, width=8.0, friction=params.Friction(mu=0.5))
    path = tmp_path / "p.nc"
    write_packing(make_packing(sc, 1), path)
    assert check.check_file(path) == []


# --------------------------------------------------------------------------- the file


@pytest.mark.parametrize("name", BUILDS)
def test_a_frictional_packing_passes_the_checker(datasets, name, tmp_path):
    ds = datasets[name]
    assert contract_problems(ds) == []
    assert check.problems(ds) == []
    path = tmp_path / "p.nc"
    write_packing(BUILDS[name](), path)
    assert check.check_file(path) == []
    assert cli.main(["check", str(path)]) == 0
    back = open_packing(path)
    for v in ("rotation_angle", *FRICTION_CONTACT_VARS, "fx", "fz"):
        np.testing.assert_array_equal(back[v].values, ds[v].values)
    assert back.attrs == ds.attrs


def test_the_frictional_file_follows_the_contract(datasets):
    """docs/data.md#friction: names, dimensions, types, units, attributes."""
    ds = datasets["sliding pyramid"]
    packing = pyramid(slide=True)
    assert ds["rotation_angle"].dims == ("particle",)
    assert ds["rotation_angle"].attrs["units"] == "rad"
    assert "rotation" in ds["rotation_angle"].attrs["long_name"]
    units = {"fn": "m0 g", "ft": "m0 g", "tangential_displacement": "d", "sliding": "1"}
    for name, unit in units.items():
        assert ds[name].dims == ("contact",) and ds[name].attrs["units"] == unit
        assert ds[name].attrs["long_name"]
    assert ds["sliding"].dtype == np.int8
    np.testing.assert_array_equal(ds["sliding"].values, [1, 1, 0, 0])
    np.testing.assert_array_equal(ds["tangential_displacement"].values, packing.contacts.xi)
    assert set(FRICTION_ATTRS) <= set(ds.attrs)
    assert ds.attrs["friction_mu"] == RATIO and ds.attrs["friction_bottom_mu"] == 0.5
    assert ds.attrs["tangential_stiffness_ratio"] == STIFFNESS_RATIO
    assert ds.attrs["tangential_damping_ratio"] == 0.5
    assert ds.attrs["torque_lever_arm"] == "radius"
    assert ds.attrs["max_torque_residual"] == packing.max_torque_residual


def _layout(path: Path) -> dict:
    with netCDF4.Dataset(path) as nc:
        variables = {
            name: (str(v.dtype), v.dimensions, sorted(v.ncattrs()))
            for name, v in nc.variables.items()
        }
        return {"variables": variables, "attrs": {k: nc.getncattr(k) for k in nc.ncattrs()}}


def test_write_packing_writes_the_file_xarray_writes_for_friction_too(tmp_path):
    ours, theirs = tmp_path / "ours.nc", tmp_path / "theirs.nc"
    packing = pyramid()
    write_packing(packing, ours)
    write_netcdf(packing_to_dataset(packing), theirs)
    assert _layout(ours) == _layout(theirs)
    with xr.open_dataset(ours) as x, xr.open_dataset(theirs) as y:
        xr.testing.assert_identical(x.load(), y.load())


def test_a_frictional_packing_needs_its_parameters_and_its_contacts():
    p = pyramid()
    if isinstance(p.scenario, _WithFriction):  # (a Scenario with Friction always has some)
        with pytest.raises(ValueError, match="without friction parameters"):
            packing_to_dataset(dataclasses.replace(p, scenario=p.scenario._scenario))
    plain = ContactList(*p.contacts[:6])
    with pytest.raises(TypeError, match="FrictionalContactList"):
        packing_to_dataset(dataclasses.replace(p, contacts=plain))


# --------------------------------------------------------------------------- corruptions


def _set(ds, name, index, value):
    ds[name].values[index] = value
    return ds


def _scaled(ds, name, index, factor):
    return _set(ds, name, index, ds[name].values[index] * factor)


def _attr(ds, name, value):
    ds.attrs[name] = value
    return ds


def _dropped_attr(ds, name):
    del ds.attrs[name]
    return ds


def _torque(ds):  # ft of disk 1's bottom contact up by 1 %, with its force and history
    dft = 0.01 * ds["ft"].values[2]
    _set(ds, "ft", 2, ds["ft"].values[2] + dft)
    _set(ds, "fx", 2, ds["fx"].values[2] - dft)  # t = (-1, 0) on the flat bottom
    return _scaled(ds, "tangential_displacement", 2, 1.01)


CORRUPTIONS = {
    "fn not Hertz": (
        lambda ds: _scaled(ds, "fn", 0, 1.001),
        "fn is not K delta^1.5 of the recomputed overlap (e.g. contact 0 (0-1): fn = 0.5005",
    ),
    "force not fn n + ft t": (
        lambda ds: _set(ds, "fx", 1, ds["fx"].values[1] + 1e-4),
        "1 contact(s) whose force (fx, fz) is not fn n + ft t (e.g. contact 1 (0-2)",
    ),
    "torque imbalance": (
        _torque,
        "not static in rotation: 1 disk(s) with |net torque| / (m g d) > force_tol 1e-09, "
        "the largest 0.000788 on disk 1",
    ),
    "Coulomb violated": (
        lambda ds: _attr(ds, "friction_mu", 0.2),
        "2 contact(s) break Coulomb, |ft| > mu fn (e.g. contact 0 (0-1): |ft| = 0.1576",
    ),
    "Coulomb violated on the bottom": (
        lambda ds: _attr(ds, "friction_bottom_mu", 0.05),
        "2 contact(s) break Coulomb, |ft| > mu fn (e.g. contact 2 (particle 1 on the bottom)",
    ),
    "sliding flag wrong": (
        lambda ds: _set(ds, "sliding", 3, 1),
        "1 contact(s) flagged sliding but below the Coulomb limit, |ft| < (1 - 1e-06) mu fn "
        "(e.g. contact 3",
    ),
    "history wrong": (
        lambda ds: _scaled(ds, "tangential_displacement", 1, 2.0),
        "1 contact(s) sticking, whose ft is not -a k_t xi of its tangential_displacement",
    ),
    "lever arm": (
        lambda ds: _attr(ds, "torque_lever_arm", "contact point"),
        "attribute torque_lever_arm = 'contact point', expected 'radius'",
    ),
    "torque residual attribute": (
        lambda ds: _attr(ds, "max_torque_residual", 1e-10),
        "max_torque_residual attribute 1e-10 differs from the recomputed",
    ),
    "unconverged in rotation": (
        lambda ds: _attr(ds, "max_torque_residual", 1e-3),
        "unconverged packing: max_torque_residual = 0.001 exceeds force_tol = 1e-09",
    ),
    "sliding not a flag": (
        lambda ds: _set(ds, "sliding", 0, 2),
        "variable 'sliding' holds values other than 0 and 1",
    ),
    "wrong units": (
        lambda ds: ds.assign(ft=ds["ft"].assign_attrs(units="N")),
        "variable 'ft' has units 'N', expected 'm0 g'",
    ),
}
for _name in FRICTION_ATTRS:
    CORRUPTIONS[f"no {_name}"] = (
        lambda ds, n=_name: _dropped_attr(ds, n),
        f"missing global attribute {_name!r}",
    )
for _name in ("rotation_angle", *FRICTION_CONTACT_VARS):
    CORRUPTIONS[f"no {_name}"] = (
        lambda ds, n=_name: ds.drop_vars(n),
        f"missing variable {_name!r}",
    )


@pytest.mark.parametrize("how", CORRUPTIONS)
def test_the_checker_reports_each_corruption(datasets, how):
    change, message = CORRUPTIONS[how]
    assert check.problems(datasets["pyramid"]) == []
    found = check.problems(change(datasets["pyramid"].copy(deep=True)))
    assert any(message in p for p in found), found


def test_a_sliding_contact_off_the_limit_is_reported(datasets):
    ds = _attr(datasets["sliding pyramid"].copy(deep=True), "friction_mu", 0.5)
    found = check.problems(ds)
    assert found == [
        "2 contact(s) flagged sliding but below the Coulomb limit, |ft| < (1 - 1e-06) mu fn "
        f"(e.g. contact 0 (0-1): |ft| = {0.5 * RATIO:.10g}, mu fn = 0.5 x 0.5 = 0.25)"
    ], found


def test_granstudy_check_names_the_file_and_the_problem(datasets, tmp_path, capsys):
    path = tmp_path / "bad.nc"
    write_netcdf(_attr(datasets["pyramid"].copy(deep=True), "friction_mu", 0.2), path)
    assert cli.main(["check", str(path)]) == 1
    out = capsys.readouterr().out
    assert out.startswith(f"FAIL {path}: 2 contact(s) break Coulomb"), out


# --------------------------------------------------------------------------- the merge


def test_the_merge_carries_the_frictional_contacts(datasets, tmp_path):
    first = datasets["pyramid"]
    second = first.copy(deep=True)
    second.attrs["seed"] = 1
    second["ft"].values[:] *= 0.5  # (no physics is checked by the merge)
    merged = merge_packings([second, first])
    assert merged_problems(merged) == []
    np.testing.assert_array_equal(merged["ft"].values[:4], first["ft"].values)
    np.testing.assert_array_equal(merged["ft"].values[4:], second["ft"].values)
    np.testing.assert_array_equal(merged["sliding"].values, np.tile(first["sliding"].values, 2))
    assert merged["sliding"].dtype == np.int8 and merged["fn"].attrs["units"] == "m0 g"
    assert merged["max_torque_residual"].dims == ("realization",)
    assert "rotation_angle" not in merged and "tangential_displacement" not in merged
    assert merged.attrs["friction_mu"] == 0.5 and merged.attrs["torque_lever_arm"] == "radius"
    path = tmp_path / "contacts.nc"
    write_netcdf(merged, path, compress=True)
    back = open_merged(path)
    np.testing.assert_array_equal(back["fn"].values, merged["fn"].values)
    bad = merged.copy(deep=True)
    bad["max_torque_residual"].values[1] = 1e-3
    assert "unconverged packings: max_torque_residual up to 0.001" in merged_problems(bad)[0]
    assert "missing variable(s) 'ft'" in merged_problems(merged.drop_vars("ft"))[0]


def test_the_merge_refuses_to_mix_frictional_and_frictionless_packings(datasets):
    first = datasets["pyramid"]
    bare = first.drop_vars(["rotation_angle", *FRICTION_CONTACT_VARS])
    bare.attrs = {k: v for k, v in first.attrs.items() if k not in FRICTION_ATTRS}
    bare.attrs["seed"] = 1
    for order in ([first, bare], [bare, first]):
        with pytest.raises(DatasetError, match="packing among the"):
            merge_packings(order)


# --------------------------------------------------------------------------- frictionless files


@pytest.mark.parametrize("name", ["flat", "arcs"])
def test_a_frictionless_file_is_what_it_was_before_friction(name):
    """Variables, types, attributes and values: those written by the code before friction."""
    reference = json.loads(REFERENCE.read_text())[name]
    packing = reference_packings()[name]
    assert packing.angle is None and np.isnan(packing.max_torque_residual)
    content = written_content(packing)
    assert content == reference
    assert not set(FRICTION_ATTRS) & {a[0] for a in content["attrs"]}


@pytest.mark.skipif(
    "GRANSTUDY_REFERENCE_SRC" not in os.environ,
    reason="set GRANSTUDY_REFERENCE_SRC to the src/ of a checkout before friction",
)
def test_granstudy_simulate_writes_the_file_it_wrote_before_friction(write_config, tmp_path):
    """A real packing, made by `granstudy simulate` here and with the reference's code."""
    config = write_config("scenarios:\n  small:\n    n_particles: 60\n    width: 8.0\n")
    here = Path(__file__).resolve().parents[1] / "src"
    files = {}
    for label, src in (("reference", os.environ["GRANSTUDY_REFERENCE_SRC"]), ("here", here)):
        files[label] = tmp_path / f"{label}.nc"
        args = ["simulate", "--config", str(config), "--scenario", "small", "--seed", "1"]
        subprocess.run(
            [sys.executable, "-m", "granstudy", *args, "--output", str(files[label])],
            env={**os.environ, "PYTHONPATH": str(src)},
            check=True,
            timeout=1800,
        )
    assert file_content(files["here"]) == file_content(files["reference"])


def test_a_contact_at_the_limit_not_flagged_sliding_is_reported(datasets):
    ds = datasets["sliding pyramid"].copy(deep=True)
    assert check.problems(ds) == []
    flagged = int(ds["sliding"].values.sum())
    assert flagged > 0
    ds["sliding"].values[:] = 0
    found = check.problems(ds)
    assert len(found) == 1 and found[0].startswith(
        f"{flagged} contact(s) not flagged sliding but at the Coulomb limit"
    ), found
