"""Frozen parameter objects: what a packing is made of and how it is made.

Units (docs/model.md#units): lengths in mean particle diameters d, time in
sqrt(d/g), mass in m0 (the mass of a disk of radius 0.5), forces in m0 g.
Gravity g = 1 points in -z.

The objects check their own consistency in ``__post_init__`` and raise
:class:`ConfigError` naming the offending field, so that no kernel ever sees
an impossible parameter.  Types and unknown keys are the JSON schema's job
(:mod:`granstudy.config`); the cross-field physics (does N fit, is the arc
radius large enough for its span) is checked here.

One module a seam: :mod:`.base` (units, :class:`ConfigError`, the checks),
:mod:`.bottom` (arcs, bottom, bottom layer), :mod:`.friction` (the contacts' friction),
:mod:`.protocol` and :mod:`.scenario` (material and scenario); this package exports them
all.
"""

from .base import ARC_SENSES, BOTTOM_SHAPES, M0, R0, SCENARIO_NAME, ConfigError, G
from .bottom import Arc, Bottom, BottomLayer
from .friction import Friction
from .protocol import Protocol
from .scenario import Material, Scenario

__all__ = [
    "ARC_SENSES",
    "BOTTOM_SHAPES",
    "M0",
    "R0",
    "SCENARIO_NAME",
    "Arc",
    "Bottom",
    "BottomLayer",
    "ConfigError",
    "Friction",
    "G",
    "Material",
    "Protocol",
    "Scenario",
]
