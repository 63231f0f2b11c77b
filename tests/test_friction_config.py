"""The configuration of frictional grains (issue #18): params.Friction, its config section, sweeps.

A frictionless scenario must keep the ``scenario_config`` it had before friction existed,
or the workflow would remake every packing of the study: the reference strings come
from the code at the commit friction branched from, run in a subprocess.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import subprocess
import sys
import tarfile
from pathlib import Path

import pytest
from snakemake.utils import update_config

import granstudy.config as cfg
from granstudy import cli
from granstudy.params import ConfigError, Friction, Scenario
from granstudy.sweeps import coordinate

REPO = Path(__file__).resolve().parents[1]
#: The last commit without friction (main when issue #18's branches started): its
#: scenario_config is what every frictionless scenario must still give.
REFERENCE_COMMIT = "e6268241fe16dd90bac9f9eafbd46d638657ae1f"
#: The configurations the workflow runs: (file, merged over config/config.yaml as a
#: --configfile is).
STUDY_CONFIGS = [
    ("config/config.yaml", False),
    ("config/quick.yaml", True),
    ("config/sweeps.yaml", True),
]
FOUR = ("mu", "bottom_mu", "tangential_stiffness_ratio", "tangential_damping_ratio")


# --------------------------------------------------------------------------- the parameters


def test_defaults_are_frictionless_with_lammps_tangential_law():
    """mu 0, bottom_mu null (= mu), kt = 2/7 kn and gammat = gamman / 2 as LAMMPS."""
    f = Friction()
    assert (f.mu, f.bottom_mu) == (0.0, None)
    assert f.tangential_stiffness_ratio == 2 / 7 and f.tangential_damping_ratio == 0.5
    assert f.bottom_coefficient == 0.0
    sc = Scenario("s")
    assert sc.friction == Friction() and not sc.frictional


def test_schema_defaults_are_the_dataclass_defaults():
    spec = cfg.schema()["$defs"]["friction"]["properties"]
    assert set(spec) == set(FOUR)
    for key, field_spec in spec.items():
        assert field_spec["default"] == getattr(Friction(), key), f"friction.{key}"


def test_bottom_mu_defaults_to_mu():
    assert Friction(mu=0.3).bottom_coefficient == 0.3
    assert Friction(mu=0.3, bottom_mu=0.8).bottom_coefficient == 0.8
    assert Friction(mu=0.3, bottom_mu=0).bottom_coefficient == 0.0
    assert type(Friction(mu=1, bottom_mu=2).bottom_coefficient) is float


@pytest.mark.parametrize(
    ("mu", "bottom_mu", "frictional"),
    [(0.0, None, False), (0.0, 0.0, False), (0.5, None, True), (0.5, 0.0, True), (0.0, 0.4, True)],
)
def test_frictional(mu, bottom_mu, frictional):
    """Friction on the pairs or on the bottom alone is frictional."""
    assert Scenario("s", friction=Friction(mu, bottom_mu)).frictional is frictional


def test_ints_are_stored_as_floats_and_minus_zero_as_zero():
    f = Friction(mu=1, bottom_mu=-0.0, tangential_stiffness_ratio=1, tangential_damping_ratio=2)
    for key in FOUR:
        assert type(getattr(f, key)) is float, key
    assert math.copysign(1.0, f.bottom_coefficient) == 1.0


BAD_FRICTION = {
    "negative mu": ({"mu": -0.1}, r"^friction\.mu: must be a finite number >= 0"),
    "nan mu": ({"mu": math.nan}, r"^friction\.mu: must be a finite number >= 0.*got nan"),
    "infinite mu": ({"mu": math.inf}, r"^friction\.mu: must be a finite number"),
    "string mu": ({"mu": "0.5"}, r"^friction\.mu: must be a finite number.*got '0\.5' \(str\)"),
    "bool mu": ({"mu": True}, r"^friction\.mu: .*got True \(bool\)"),
    "negative bottom_mu": (
        {"bottom_mu": -1},
        r"^friction\.bottom_mu: .*or null \(= friction\.mu\)",
    ),
    "zero stiffness ratio": (
        {"tangential_stiffness_ratio": 0},
        r"^friction\.tangential_stiffness_ratio: must be a finite number > 0, got 0\.0",
    ),
    "negative damping ratio": (
        {"tangential_damping_ratio": -0.5},
        r"^friction\.tangential_damping_ratio: must be a finite number > 0",
    ),
    "infinite stiffness ratio": (
        {"tangential_stiffness_ratio": math.inf},
        r"^friction\.tangential_stiffness_ratio: must be a finite number > 0, got inf",
    ),
    "string damping ratio": (
        {"tangential_damping_ratio": "half"},
        r"^friction\.tangential_damping_ratio: .*got 'half' \(str\)",
    ),
}


@pytest.mark.parametrize("case", BAD_FRICTION)
def test_bad_friction_is_refused(case):
    kwargs, message = BAD_FRICTION[case]
    with pytest.raises(ConfigError, match=message):
        Friction(**kwargs)


def test_friction_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Friction().mu = 0.5  # type: ignore[misc]


# --------------------------------------------------------------------------- the config file


def test_the_section_reaches_the_scenario_and_merges_key_by_key(write_config):
    """Defaults give the tangential law, a scenario its mu; a scenario without one inherits."""
    conf = cfg.load(
        write_config(
            """
            defaults:
              n_particles: 200
              width: 12.0
              friction: {tangential_stiffness_ratio: 0.4, mu: 0.2}
            scenarios:
              own: {friction: {mu: 1, bottom_mu: 0.1}}
              inherits: {}
              plain: {friction: {mu: 0}}
            """
        )
    )
    own = cfg.scenario(conf, "own").friction
    assert own == Friction(1.0, 0.1, 0.4)
    assert cfg.scenario(conf, "inherits").friction == Friction(0.2, None, 0.4)
    plain = cfg.scenario(conf, "plain")
    assert plain.friction == Friction(0.0, None, 0.4) and not plain.frictional
    # a frictionless scenario's identity is that of a scenario without the section
    bare = Scenario("plain", n_particles=200, width=12.0)
    assert plain.scenario_config() == bare.scenario_config()


#: case -> (the scenario's YAML friction section, what the message must say)
BAD_YAML = {
    "negative mu": (
        "{mu: -0.5}",
        r"scenarios\.s\.friction\.mu: -0\.5 is less than the minimum of 0",
    ),
    "zero stiffness ratio": (
        "{tangential_stiffness_ratio: 0}",
        r"scenarios\.s\.friction\.tangential_stiffness_ratio: 0 is less than or equal to "
        r"the minimum of 0",
    ),
    "negative damping ratio": (
        "{tangential_damping_ratio: -1.0}",
        r"scenarios\.s\.friction\.tangential_damping_ratio: -1\.0 is less than or equal to",
    ),
    "string mu": ("{mu: lots}", r"scenarios\.s\.friction\.mu: 'lots' is not of type 'number'"),
    "bool mu": ("{mu: true}", r"scenarios\.s\.friction\.mu: True is not of type 'number'"),
    "string bottom_mu": (
        "{bottom_mu: same}",
        r"scenarios\.s\.friction\.bottom_mu: 'same' is not of type 'number', 'null'",
    ),
    "nan mu": ("{mu: .nan}", r"scenarios\.s\.friction\.mu: must be a finite number >= 0"),
    "infinite ratio": (
        "{tangential_stiffness_ratio: .inf}",
        r"scenarios\.s\.friction\.tangential_stiffness_ratio: must be a finite number > 0",
    ),
    "unknown key": (
        "{muu: 0.5}",
        r"scenarios\.s\.friction: unknown key\(s\) 'muu'; allowed keys: bottom_mu, mu, "
        r"tangential_damping_ratio, tangential_stiffness_ratio",
    ),
    "not a mapping": ("0.5", r"scenarios\.s\.friction: 0\.5 is not of type 'object'"),
}


@pytest.mark.parametrize("case", BAD_YAML)
def test_bad_friction_in_the_config_file_is_refused(write_config, case):
    section, message = BAD_YAML[case]
    path = write_config(f"scenarios:\n  s:\n    friction: {section}\n")
    with pytest.raises(ConfigError, match=message):
        cfg.load(path)


def test_bad_friction_in_the_defaults_is_refused(write_config):
    path = write_config("defaults:\n  friction: {mu: -1, kt: 2}\nscenarios:\n  s: {}\n")
    with pytest.raises(ConfigError) as err:
        cfg.load(path)
    assert "defaults.friction: unknown key(s) 'kt'" in str(err.value)
    assert "defaults.friction.mu: -1 is less than the minimum of 0" in str(err.value)


def test_simulate_refuses_bad_friction_before_any_compute(
    write_config, tmp_path, monkeypatch, capsys
):
    """As a user runs it: exit status 2, the field named, nothing made or written."""

    def no_compute(*args, **kwargs):
        raise AssertionError("a packing was started")

    monkeypatch.setattr("granstudy.packing.make_packing", no_compute)
    path = write_config(
        "scenarios:\n  s:\n    n_particles: 200\n    width: 12.0\n    friction: {mu: .nan}\n"
    )
    out = tmp_path / "p.nc"
    argv = ["simulate", "--config", str(path), "--scenario", "s", "--seed", "0"]
    assert cli.main([*argv, "--output", str(out)]) == 2
    assert "scenarios.s.friction.mu: must be a finite number >= 0" in capsys.readouterr().err
    assert not out.exists()


# --------------------------------------------------------------------------- scenario_config


def test_a_frictional_scenario_config_has_the_four_numbers():
    f = Friction(mu=0.5, tangential_stiffness_ratio=0.3, tangential_damping_ratio=0.7)
    got = json.loads(Scenario("s", friction=f).scenario_config())["friction"]
    assert got == {
        "mu": 0.5,
        "bottom_mu": 0.5,
        "tangential_stiffness_ratio": 0.3,
        "tangential_damping_ratio": 0.7,
    }
    bottom_only = json.loads(Scenario("s", friction=Friction(0, 0.4)).scenario_config())
    assert bottom_only["friction"]["mu"] == 0.0 and bottom_only["friction"]["bottom_mu"] == 0.4


def test_scenario_config_is_the_physics():
    """bottom_mu null and bottom_mu = mu are one physics; another mu or ratio is another."""

    def config_of(**kwargs) -> str:
        return Scenario("s", friction=Friction(**kwargs)).scenario_config()

    assert config_of(mu=0.5) == config_of(mu=0.5, bottom_mu=0.5) == config_of(mu=1 / 2)
    assert config_of(mu=0.5) != config_of(mu=0.5, bottom_mu=0.0)
    assert config_of(mu=0.5) != config_of(mu=0.6)
    assert config_of(mu=0.5) != config_of(mu=0.5, tangential_stiffness_ratio=0.5)
    assert config_of(mu=0.5) != config_of(mu=0.5, tangential_damping_ratio=1.0)
    # no friction anywhere: the tangential law is never used, and not part of the identity
    assert config_of(tangential_stiffness_ratio=1.0) == Scenario("s").scenario_config()


def study_config(path: str, over_default: bool) -> dict:
    """The config as the workflow (common.smk) sees it, before validation."""
    config = cfg.load_yaml(REPO / path)
    if over_default:
        base = cfg.load_yaml(REPO / "config" / "config.yaml")
        update_config(base, config)
        config = base
    return config


#: Run by the reference code: every scenario's scenario_config, sweeps expanded.
REFERENCE_SCRIPT = """
import json, sys
import granstudy, granstudy.config as cfg
assert granstudy.__file__.startswith(sys.argv[1]), granstudy.__file__
out = {}
for label, config in json.load(sys.stdin).items():
    cfg.validate(config)
    cfg.expand_sweeps(config)
    out[label] = {name: cfg.scenario_config(config, name) for name in config["scenarios"]}
print(json.dumps(out))
"""


def scenario_configs(configs: dict[str, dict]) -> dict[str, dict[str, str]]:
    out = {}
    for label, config in configs.items():
        cfg.validate(config)
        cfg.expand_sweeps(config)
        out[label] = {name: cfg.scenario_config(config, name) for name in config["scenarios"]}
    return out


def reference_scenario_configs(configs: dict[str, dict], tmp_path: Path) -> dict:
    """What the code at REFERENCE_COMMIT gives for ``configs``, from a subprocess."""
    try:
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", REFERENCE_COMMIT, "src/granstudy"],
            check=True,
            capture_output=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError) as err:
        pytest.skip(f"no git history with the reference commit {REFERENCE_COMMIT[:9]} ({err})")
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(tmp_path, filter="data")
    src = tmp_path / "src"
    done = subprocess.run(
        [sys.executable, "-c", REFERENCE_SCRIPT, str(src)],
        input=json.dumps(configs),
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(src)},
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_study_scenarios_keep_their_scenario_config(tmp_path):
    """Every scenario (sweep points included) of the study's configs: no friction section,
    and the very string the code without friction gives, so that no packing is remade."""
    configs = {path: study_config(path, over) for path, over in STUDY_CONFIGS}
    reference = reference_scenario_configs(configs, tmp_path)
    now = scenario_configs(configs)
    assert set(now) == set(reference)
    for label, strings in now.items():
        assert strings.keys() == reference[label].keys(), label
        for name, text in strings.items():
            assert "friction" not in json.loads(text), f"{label}: {name}"
            assert text == reference[label][name], f"{label}: {name}"


# --------------------------------------------------------------------------- sweeps


SWEEP = """
defaults:
  n_particles: 200
  width: 12.0
  friction: {tangential_damping_ratio: 0.25}
scenarios:
  base: {realizations: 2}
sweeps:
  fric:
    base: base
    seeds: {first: 1000, count: 2}
    axes:
      friction.mu: [0, 0.01, 0.5, 1, 10]
"""


def test_a_sweep_over_mu_builds_scenarios_with_those_mu(write_config):
    conf = cfg.load(write_config(SWEEP))
    axis = cfg.sweeps(conf)["fric"].axes[0]
    assert axis.name == "friction_mu" and coordinate(axis) == [0.0, 0.01, 0.5, 1.0, 10.0]
    cfg.expand_sweeps(conf)
    want = {"mu_0": 0.0, "mu_0p01": 0.01, "mu_0p5": 0.5, "mu_1": 1.0, "mu_10": 10.0}
    for label, mu in want.items():
        sc = cfg.scenario(conf, f"fric-{label}")
        assert sc.friction == Friction(mu, None, tangential_damping_ratio=0.25)
        assert sc.friction.bottom_coefficient == mu and sc.frictional is (mu > 0)
    strings = {cfg.scenario_config(conf, f"fric-{label}") for label in want}
    assert len(strings) == len(want)


def test_a_sweep_refuses_a_negative_mu(write_config):
    path = write_config(SWEEP.replace("[0, 0.01, 0.5, 1, 10]", "[0.5, -0.5]"))
    with pytest.raises(ConfigError, match=r"sweeps\.fric\.axes\.friction\.mu\[1\]: value -0\.5"):
        cfg.load(path)


def test_a_sweep_refuses_an_unknown_friction_field(write_config):
    path = write_config(SWEEP.replace("friction.mu:", "friction.coefficient:"))
    with pytest.raises(ConfigError, match=r"'coefficient' is not a field of friction; allowed: "):
        cfg.load(path)
