"""One registry of variable metadata: units and long names for every variable granstudy writes.

Units follow STUDY.md section 1: lengths in mean particle diameters ("d"), masses
in m0 ("m0"), forces in m0 g ("m0 g"), times in sqrt(d/g); "1" is dimensionless.
:func:`annotate` applies the registry to a Dataset and refuses variables it does
not know, so no file leaves granstudy without units.
"""

from __future__ import annotations

import xarray as xr

#: name -> (units, long_name)
VARIABLES: dict[str, tuple[str, str]] = {
    # per particle
    "x": ("d", "horizontal position of the particle centre"),
    "z": ("d", "vertical position of the particle centre"),
    "radius": ("d", "particle radius"),
    "mass": ("m0", "particle mass"),
    "h": ("d", "height of the particle centre above the bottom surface beneath it"),
    "realization": ("1", "index of the realization the particle or contact belongs to"),
    "weight": ("m0 g", "particle weight W: own weight plus the downward forces from above"),
    "n_c": ("1", "number of particles above that press on the particle"),
    "bottom_layer": ("1", "1 if the particle touches the bottom, else 0"),
    "bottom_class": ("1", "bottom-layer class: -1 not in the bottom layer, else index into bottom_class_names"),
    # per contact
    "a": ("1", "index of the particle the force acts on"),
    "b": ("1", "index of the other particle (-1: the bottom)"),
    "fx": ("m0 g", "horizontal component of the force exerted on a by b"),
    "fz": ("m0 g", "vertical component of the force exerted on a by b"),
    "overlap": ("d", "overlap delta of the two bodies"),
    "arc": ("1", "index of the bottom arc touched (0 on a flat bottom; -1: a particle pair)"),
    "contact_realization": ("1", "index of the realization the contact belongs to"),
    # per realization
    "seed": ("1", "random seed of the realization"),
    "max_residual": ("1", "max over particles of |net force| / (m g)"),
    # bottom profile
    "arc_x0": ("d", "left end of the bottom arc"),
    "arc_x1": ("d", "right end of the bottom arc"),
    "arc_curvature_radius": ("d", "radius of curvature of the bottom arc"),
    "arc_sense": ("1", "sense of the bottom arc: +1 convex (hill), -1 concave (valley)"),
}


def register(name: str, units: str, long_name: str) -> None:
    """Add a variable to the registry (for analysis outputs defined elsewhere)."""
    if name in VARIABLES and VARIABLES[name] != (units, long_name):
        raise ValueError(f"variable {name!r} is already registered with other metadata")
    VARIABLES[name] = (units, long_name)


def annotate(ds: xr.Dataset) -> xr.Dataset:
    """Set ``units`` and ``long_name`` on every data variable and coordinate of ``ds``.

    Raises
    ------
    KeyError
        If a variable has no registry entry.
    """
    for name in list(ds.variables):
        if name not in VARIABLES:
            raise KeyError(f"variable {name!r} has no entry in granstudy.metadata.VARIABLES")
        units, long_name = VARIABLES[name]
        ds[name].attrs.update(units=units, long_name=long_name)
    return ds
