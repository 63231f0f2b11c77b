"""The frictional protocol (docs/protocol.md#friction): its quench and its errors."""

from __future__ import annotations

import dataclasses

import pytest

from granstudy.failures import PackingError
from granstudy.packing import make_packing
from granstudy.params import Friction, Scenario


def test_a_frictional_quench_that_spends_its_budget_is_rescued():
    """A FIRE that spends protocol.max_quench_steps is rescued (damped dynamics from where
    it stopped, then FIRE with a budget of its own: docs/protocol.md#friction); a rescue
    that spends its budget too is an error naming the seed, the residuals and the field."""
    scenario = Scenario("restart", n_particles=120, width=8.0, friction=Friction(mu=0.5))
    plain = make_packing(scenario, 0)
    assert not plain.log.rescued

    def with_budget(steps):
        protocol = dataclasses.replace(scenario.protocol, max_quench_steps=steps)
        return dataclasses.replace(scenario, protocol=protocol)

    rescued = make_packing(with_budget(int(0.7 * plain.log.quench_steps)), 0)
    assert rescued.log.rescued
    assert rescued.max_residual <= 1e-9 and rescued.max_torque_residual <= 1e-9
    with pytest.raises(PackingError, match=r"seed 0: the frictional quench did not converge"):
        make_packing(with_budget(10), 0)
