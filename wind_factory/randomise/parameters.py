"""The airframe parameters a randomisation may draw, their nominal values, their physical
ranges, and how a set of drawn values makes an in-house `Airframe`.

A parameter is
- any property an aircraft file declares with ``<property value=...>`` in a component file
  (Maraal's aerodynamic coefficients, the thrust-law family's T_max and
  propeller terms; not the control limits), keyed by its JSBSim path (``maraal/aero/CD0``);
- the thrust law's blend ``*/thrust/propeller-fraction`` (declared by each model file: 0 at
  the paper level, 1 at the full level; `wind_factory.model.propulsion`);
- the payload point mass: ``payload/mass-kg`` and its location ``payload/x-m``,
  ``payload/z-m`` (JSBSim's structural frame: x aft, z up), which move the mass, the CG and
  the inertia (JSBSim: ``inertia/pointmass-*[0]``, `wind_factory.jsbsim.properties.PAYLOAD`;
  in-house: `airframe.Balance`). The payload stays on the plane of symmetry.

The same values go to JSBSim (set at run time before the trim, `wind_factory.jsbsim.
parameters`) and to the in-house model (`airframe_with`). Nothing here imports jsbsim.
"""

from __future__ import annotations

import math
from dataclasses import fields, replace
from functools import lru_cache
from pathlib import Path
from typing import Mapping

from ..jsbsim.properties import PAYLOAD, Declared
from ..model.airframe import AeroCoefficients, Airframe
from ..xmlfiles import aircraft_elements

PAYLOAD_KEYS = tuple(PAYLOAD)
#: physical ranges by path suffix: a drawn value outside is refused before anything runs
#: (a drag coefficient below zero, an Oswald factor above 1, a thrust fraction outside the
#: family, a negative payload). Others: any finite value.
_PHYSICAL: dict[str, tuple[float, float]] = {
    Declared.aero("CD0"): (0.0, math.inf),
    Declared.aero("oswald_e"): (1e-6, 1.0),
    Declared.aero("CLalpha"): (1e-6, math.inf),
    Declared.thrust_max_n: (0.0, math.inf),
    Declared.propeller_fraction: (0.0, 1.0),
    Declared.propeller_disk_area_m2: (0.0, math.inf),
    Declared.propeller_c: (0.0, math.inf),
    Declared.propeller_k_motor_mps: (0.0, math.inf),
    Declared.elevator_max_rad: (1e-6, math.pi / 2),
    Declared.aileron_max_rad: (1e-6, math.pi / 2),
    Declared.rudder_max_rad: (1e-6, math.pi / 2),
    "payload/mass-kg": (0.0, math.inf),
}
#: the payload may sit at most this far from the empty airframe's CG [m], and weigh at most
#: this many times the empty airframe
PAYLOAD_REACH_M = 1.0
PAYLOAD_MAX_MASS_RATIO = 1.0


def physical_range(path: str, airframe: Airframe) -> tuple[float, float]:
    """[lo, hi] a value of parameter ``path`` must lie in."""
    b = airframe.balance
    if path == "payload/mass-kg":
        return (0.0, PAYLOAD_MAX_MASS_RATIO * (b.empty.m_kg if b else airframe.mass.m_kg))
    if path in ("payload/x-m", "payload/z-m"):
        c = (b.empty_cg_m if b else (0.0, 0.0, 0.0))[0 if path.endswith("x-m") else 2]
        return (c - PAYLOAD_REACH_M, c + PAYLOAD_REACH_M)
    for suffix, rng in _PHYSICAL.items():
        if path.endswith("/" + suffix):
            return rng
    return (-math.inf, math.inf)


@lru_cache(maxsize=32)
def _declared(xml_path: str) -> tuple[tuple[str, float], ...]:
    els = aircraft_elements(Path(xml_path))
    out: dict[str, float] = {}
    for tag, el in els.items():
        if tag in ("system",):
            continue
        for p in el.iter("property"):
            name = (p.text or "").strip()
            if p.get("value") is None or not name:
                continue
            if tag == "_systems" and not name.endswith("/" + Declared.propeller_fraction):
                continue        # a model switch (fidelity/full), not a parameter
            if "/limits/" in name:
                # not randomised: the control limits map a command to a deflection (the
                # FCS's scaling, which the solvers read once), so a dataset's commands would
                # change meaning between rows
                continue
            out.setdefault(name, float(p.get("value")))
    return tuple(out.items())


def nominal_parameters(airframe: Airframe) -> dict[str, float]:
    """Every parameter of ``airframe`` (read from its file) with its nominal value."""
    out = dict(_declared(airframe.xml_path))
    if airframe.balance is not None:
        b = airframe.balance
        out.update({"payload/mass-kg": b.payload_kg, "payload/x-m": b.payload_m[0],
                    "payload/z-m": b.payload_m[2]})
    return out


#: in-house field of each suffix: (dataclass attribute of Airframe, field)
_INHOUSE: dict[str, tuple[str, str]] = {
    **{Declared.aero(f.name): ("aero", f.name) for f in fields(AeroCoefficients)},
    Declared.elevator_max_rad: ("limits", "elevator_max_rad"),
    Declared.aileron_max_rad: ("limits", "aileron_max_rad"),
    Declared.rudder_max_rad: ("limits", "rudder_max_rad"),
    Declared.thrust_max_n: ("thrust", "T_max_N"),
    Declared.propeller_fraction: ("thrust", "propeller_fraction"),
    Declared.propeller_disk_area_m2: ("thrust", "disk_area_m2"),
    Declared.propeller_c: ("thrust", "C_prop"),
    Declared.propeller_k_motor_mps: ("thrust", "k_motor_mps"),
}


@lru_cache(maxsize=1024)
def inhouse_field(path: str) -> tuple[str, str] | None:
    """(Airframe attribute, field) the in-house model holds ``path`` in; None: it has none
    (a full-level-only property such as the stall's)."""
    if path in PAYLOAD:
        return ("balance", path)
    return next((v for s, v in _INHOUSE.items() if path.endswith("/" + s)), None)


def airframe_with(airframe: Airframe, params: Mapping[str, float] | tuple) -> Airframe:
    """``airframe`` with the parameters set (a mapping or (path, value) pairs): the in-house
    model of that airframe. ValueError for a parameter the in-house model does not have."""
    items = dict(params)
    if not items:
        return airframe
    groups: dict[str, dict[str, float]] = {}
    payload: dict[str, float] = {}
    for path, value in items.items():
        where = inhouse_field(path)
        if where is None:
            raise ValueError(f"{path}: the in-house model has no such parameter")
        if where[0] == "balance":
            payload[path] = float(value)
        else:
            groups.setdefault(where[0], {})[where[1]] = float(value)
    new = {k: replace(getattr(airframe, k), **v) for k, v in groups.items()}
    if payload:
        b = airframe.balance
        if b is None:
            raise ValueError("the airframe has no payload point mass")
        loc = list(b.payload_m)
        loc[0] = payload.get("payload/x-m", loc[0])
        loc[2] = payload.get("payload/z-m", loc[2])
        b = replace(b, payload_kg=payload.get("payload/mass-kg", b.payload_kg), payload_m=tuple(loc))
        new["balance"] = b
        new["mass"] = b.mass_properties()
    return replace(airframe, **new)
