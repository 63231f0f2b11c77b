"""Tangential friction at the contacts: the Coulomb coefficients and the tangential law.

The law is LAMMPS's ``pair_style gran/hertz/history`` and ``fix wall/gran
hertz/history`` (issue #18; docs/model.md describes the contact law): an elastic
tangential displacement per contact, a tangential force from it capped at ``mu``
times the normal force.  ``mu = 0`` on the pairs and the bottom is the frictionless
model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import floatify, require

#: LAMMPS's default tangential stiffness, kt = 2/7 kn (``gran/hertz/history`` with kt NULL).
DEFAULT_TANGENTIAL_STIFFNESS_RATIO = 2.0 / 7.0
#: LAMMPS's default tangential damping, gammat = gamman / 2 (``gran/hertz/history`` with
#: gammat NULL).
DEFAULT_TANGENTIAL_DAMPING_RATIO = 0.5


def _number(value: object, field_name: str, allowed: str) -> float:
    """``value`` as a float, refusing what is not a real number (bools and strings included)."""
    require(
        isinstance(value, int | float) and not isinstance(value, bool),
        field_name,
        f"must be {allowed}, got {value!r} ({type(value).__name__})",
    )
    assert isinstance(value, int | float)
    number = float(value)
    require(math.isfinite(number), field_name, f"must be {allowed}, got {number}")
    return number + 0.0  # -0.0 -> 0.0: the same physics, the same scenario_config


@dataclass(frozen=True)
class Friction:
    """The friction of the contacts (Coulomb, with an elastic tangential displacement).

    Attributes
    ----------
    mu : float
        Coulomb coefficient of the disk-disk contacts: |f_t| <= mu f_n.  0 (the
        default): frictionless, the model without tangential forces.
    bottom_mu : float or None
        Coulomb coefficient of the disk-bottom contacts; None (the default): ``mu``.
        :attr:`bottom_coefficient` is the resolved value.
    tangential_stiffness_ratio : float
        k_t / k: the tangential spring constant in units of the normal Hertz constant
        (of the pairs, or of the bottom for the bottom's contacts); 2/7 (the default)
        is LAMMPS's default kt = 2/7 kn.
    tangential_damping_ratio : float
        gamma_t / gamma_n: the tangential damping in units of the normal damping (of
        the pairs, or of the bottom); 0.5 (the default) is LAMMPS's default
        gammat = gamman / 2.
    """

    mu: float = 0.0
    bottom_mu: float | None = None
    tangential_stiffness_ratio: float = DEFAULT_TANGENTIAL_STIFFNESS_RATIO
    tangential_damping_ratio: float = DEFAULT_TANGENTIAL_DAMPING_RATIO

    def __post_init__(self) -> None:
        floatify(self)
        coefficient = "a finite number >= 0 (0: frictionless)"
        ratio = "a finite number > 0"
        allowed = {
            "mu": coefficient,
            "bottom_mu": f"{coefficient} or null (= friction.mu)",
            "tangential_stiffness_ratio": ratio,
            "tangential_damping_ratio": ratio,
        }
        for name, text in allowed.items():
            value = getattr(self, name)
            if name == "bottom_mu" and value is None:
                continue
            number = _number(value, f"friction.{name}", text)
            ok = number >= 0 if name in ("mu", "bottom_mu") else number > 0
            require(ok, f"friction.{name}", f"must be {text}, got {number}")
            object.__setattr__(self, name, number)

    @property
    def bottom_coefficient(self) -> float:
        """The Coulomb coefficient of the disk-bottom contacts: ``bottom_mu``, or ``mu``."""
        return self.mu if self.bottom_mu is None else self.bottom_mu
