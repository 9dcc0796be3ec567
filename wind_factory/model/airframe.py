"""One source of truth for the airframe: frozen dataclasses read from the aircraft's JSBSim
files (``aircraft/maraal/``), never typed a second time in Python.

Numbers are the values JSBSim flies, in SI: each one is converted from the XML unit the
way JSBSim's loader converts it (`wind_factory.jsbsim.units.xml_value_si`). The coefficients
are the ``<property value=...>`` declarations of the aircraft's component files, looked up
by suffix (``.../aero/CL0``, `wind_factory.jsbsim.properties.Declared`), so any airframe
written in the same way can be read. Reading them does not import ``jsbsim``
(`wind_factory.xmlfiles` reads the files).
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

from ..jsbsim.errors import AircraftLoadError
from ..jsbsim.location import aircraft_xml
from ..jsbsim.properties import Declared
from ..jsbsim.units import xml_value_si
from ..xmlfiles import aircraft_elements


@dataclass(frozen=True)
class Geometry:
    S_m2: float       # wing area [m^2]
    b_m: float        # wing span [m]
    c_m: float        # mean aerodynamic chord [m]

    @property
    def aspect_ratio(self) -> float:
        return self.b_m ** 2 / self.S_m2


@dataclass(frozen=True)
class MassProperties:
    m_kg: float
    Ixx_kgm2: float
    Iyy_kgm2: float
    Izz_kgm2: float
    Ixz_kgm2: float   # integral of x z dm in body axes (the paper's I_xz, Eqs. 4-6)

    def gammas(self) -> tuple[float, float, float, float, float, float]:
        """Gamma_1..Gamma_6 of Eqs. 4 and 6, derived from Euler's equations with
        J = [[Ixx, -Ixz], [-Ixz, Izz]] (docs/paper-departures.md §7: Gamma_5 is
        ((Ixx - Iyy) Ixx + Ixz^2) / G, not as printed in Table 1)."""
        Ixx, Iyy, Izz, Ixz = self.Ixx_kgm2, self.Iyy_kgm2, self.Izz_kgm2, self.Ixz_kgm2
        G = Ixx * Izz - Ixz ** 2
        return (Ixz * (Ixx - Iyy + Izz) / G,
                (Izz * (Izz - Iyy) + Ixz ** 2) / G,
                Izz / G,
                Ixz / G,
                ((Ixx - Iyy) * Ixx + Ixz ** 2) / G,
                Ixx / G)


@dataclass(frozen=True)
class AeroCoefficients:
    """Eqs. 19-21 plus moment coefficients. Rate derivatives are per unit of the
    non-dimensional rate (q c/2V, p b/2V, ...); control derivatives per rad."""
    CL0: float
    CLalpha: float
    CLde: float
    CLq: float
    CLalphadot: float
    CD0: float
    oswald_e: float
    CY0: float
    CYbeta: float
    CYda: float
    CYdr: float
    CYp: float
    CYr: float
    CYbetadot: float
    Cl0: float
    Clbeta: float
    Clp: float
    Clr: float
    Clda: float
    Cldr: float
    Cm0: float
    Cmalpha: float
    Cmq: float
    Cmalphadot: float
    Cmde: float
    Cn0: float
    Cnbeta: float
    Cnp: float
    Cnr: float
    Cnda: float
    Cndr: float


@dataclass(frozen=True)
class ControlLimits:
    """Symmetric surface limits (the bounds of Eq. 27) [rad]; JSBSim's normalised command
    c in [-1, 1] deflects the surface by c x limit."""
    elevator_max_rad: float
    aileron_max_rad: float
    rudder_max_rad: float


@dataclass(frozen=True)
class Thrust:
    """The thrust-law family of ``thrust.xml`` (`wind_factory.model.propulsion.thrust_N`):
    T = (1 - f) throttle T_max + f 0.5 rho S_prop C_prop ((k_motor throttle)^2 - V^2);
    f = 0 is the paper level (Eq. 16, thrust proportional to throttle), f = 1 the full
    level's Beard & McLain propeller. The propeller terms default to 0 for an airframe that
    declares only T_max."""
    T_max_N: float
    propeller_fraction: float = 0.0
    disk_area_m2: float = 0.0
    C_prop: float = 0.0
    k_motor_mps: float = 0.0


@dataclass(frozen=True)
class Balance:
    """Where the masses and the force application points are, JSBSim's structural frame
    (x aft, y right, z up) [m]: the empty airframe (mass, CG, inertia about its CG, the
    in-house convention I_xz = integral of x z dm, body axes), the payload point mass, the
    aerodynamic reference point and the thrust point. `mass_properties` and the arms are
    what the dynamics use."""
    empty: MassProperties
    empty_cg_m: tuple[float, float, float]
    payload_kg: float
    payload_m: tuple[float, float, float]
    aero_rp_m: tuple[float, float, float]
    thrust_point_m: tuple[float, float, float]

    @property
    def cg_m(self) -> tuple[float, float, float]:
        m0, mp = self.empty.m_kg, self.payload_kg
        if mp == 0.0:
            return self.empty_cg_m
        return tuple((m0 * a + mp * b) / (m0 + mp)
                     for a, b in zip(self.empty_cg_m, self.payload_m, strict=True))

    def body_arm_m(self, point_m) -> tuple[float, float, float]:
        """A structural point relative to the CG, body axes (x fwd, y right, z down) [m]."""
        cg = self.cg_m
        return (-(point_m[0] - cg[0]), point_m[1] - cg[1], -(point_m[2] - cg[2]))

    def mass_properties(self) -> MassProperties:
        """Mass and inertia about the CG: the empty airframe's moved by the parallel-axis
        theorem plus the payload point mass (what JSBSim's FGMassBalance does)."""
        e, mp = self.empty, self.payload_kg
        if mp == 0.0:
            return e
        terms = [(e.m_kg, self.body_arm_m(self.empty_cg_m)), (mp, self.body_arm_m(self.payload_m))]
        Ixx, Iyy, Izz, Ixz = e.Ixx_kgm2, e.Iyy_kgm2, e.Izz_kgm2, e.Ixz_kgm2
        for m, (x, y, z) in terms:
            Ixx += m * (y * y + z * z)
            Iyy += m * (x * x + z * z)
            Izz += m * (x * x + y * y)
            Ixz += m * x * z
        return MassProperties(m_kg=e.m_kg + mp, Ixx_kgm2=Ixx, Iyy_kgm2=Iyy, Izz_kgm2=Izz, Ixz_kgm2=Ixz)


@dataclass(frozen=True)
class Planet:
    """A spherical planet (the paper level's): gravity g = GM / (R + h)^2."""
    radius_m: float
    GM_m3ps2: float
    rotation_radps: float
    J2: float

    def gravity(self, altitude_m):
        return self.GM_m3ps2 / (self.radius_m + altitude_m) ** 2


@dataclass(frozen=True)
class Airframe:
    name: str
    xml_path: str
    fidelity: str              # 'paper' or 'full' (the level the JSBSim file flies)
    geometry: Geometry
    mass: MassProperties
    aero: AeroCoefficients
    limits: ControlLimits
    thrust: Thrust
    planet: Planet | None      # None: JSBSim's default rotating WGS84 Earth
    balance: Balance | None = None   # None: everything at the CG (no moment transfer)

    @property
    def aero_arm_b_m(self) -> tuple[float, float, float]:
        """The aerodynamic reference point relative to the CG, body axes [m]."""
        return (0.0, 0.0, 0.0) if self.balance is None else self.balance.body_arm_m(self.balance.aero_rp_m)

    @property
    def thrust_arm_b_m(self) -> tuple[float, float, float]:
        """The thrust point relative to the CG, body axes [m]."""
        return ((0.0, 0.0, 0.0) if self.balance is None
                else self.balance.body_arm_m(self.balance.thrust_point_m))

    @property
    def k_induced(self) -> float:
        """k = 1 / (pi AR e) (Eq. 24 corrected, docs/paper-departures.md §6)."""
        return 1.0 / (math.pi * self.geometry.aspect_ratio * self.aero.oswald_e)


def _declared_properties(elements: dict[str, ET.Element]) -> dict[str, float]:
    props: dict[str, float] = {}
    for tag, el in elements.items():
        if tag == "system":
            continue
        for p in el.iter("property"):
            if p.get("value") is not None and p.text:
                props.setdefault(p.text.strip(), float(p.get("value")))
    return props


def _by_suffix(props: dict[str, float], suffix: str, xml: Path) -> float:
    hits = [v for k, v in props.items() if k == suffix or k.endswith("/" + suffix)]
    if len(hits) != 1:
        raise AircraftLoadError(
            f"aircraft file {xml}: the in-house model needs exactly one property '*/{suffix}', "
            f"found {len(hits)}")
    return hits[0]


def _number(el: ET.Element | None, tag: str, kind: str, xml: Path, default: float | None = None) -> float:
    node = None if el is None else el.find(tag)
    if node is None or node.text is None:
        if default is not None:
            return default
        raise AircraftLoadError(f"aircraft file {xml}: missing <{tag}>")
    return xml_value_si(float(node.text), node.get("unit"), kind)


_AERO_SUFFIX = {f.name: Declared.aero(f.name) for f in fields(AeroCoefficients)}


@lru_cache(maxsize=32)
def _load(xml_path: str) -> Airframe:
    xml = Path(xml_path)
    els = aircraft_elements(xml)
    props = _declared_properties(els)
    metrics, mb = els.get("metrics"), els.get("mass_balance")
    geometry = Geometry(S_m2=_number(metrics, "wingarea", "area", xml),
                        b_m=_number(metrics, "wingspan", "length", xml),
                        c_m=_number(metrics, "chord", "length", xml))
    # JSBSim (negated_crossproduct_inertia="true", the default): <ixz> = -integral(x z dm)
    negated = (mb is None) or mb.get("negated_crossproduct_inertia", "true") != "false"
    ixz_xml = _number(mb, "ixz", "inertia", xml, default=0.0)
    mass = MassProperties(m_kg=_number(mb, "emptywt", "mass", xml),
                          Ixx_kgm2=_number(mb, "ixx", "inertia", xml),
                          Iyy_kgm2=_number(mb, "iyy", "inertia", xml),
                          Izz_kgm2=_number(mb, "izz", "inertia", xml),
                          Ixz_kgm2=-ixz_xml if negated else ixz_xml)
    pointmasses = [] if mb is None else mb.findall("pointmass")
    if len(pointmasses) > 1:
        raise AircraftLoadError(f"aircraft file {xml}: the in-house model supports one point mass "
                                f"(the payload), found {len(pointmasses)}")
    payload_kg, payload_m = 0.0, None
    if pointmasses:
        pm = pointmasses[0]
        if pm.find("inertia") is not None or pm.find("form") is not None:
            raise AircraftLoadError(f"aircraft file {xml}: the payload point mass must have no inertia "
                                    f"of its own")
        payload_kg = _number(pm, "weight", "mass", xml)
        payload_m = _location(pm.find("location"), xml)
    aero = AeroCoefficients(**{k: _by_suffix(props, s, xml) for k, s in _AERO_SUFFIX.items()})
    limits = ControlLimits(elevator_max_rad=_by_suffix(props, Declared.elevator_max_rad, xml),
                           aileron_max_rad=_by_suffix(props, Declared.aileron_max_rad, xml),
                           rudder_max_rad=_by_suffix(props, Declared.rudder_max_rad, xml))
    systems = els.get("_systems")
    sysprops = {} if systems is None else {p.text.strip(): float(p.get("value"))
                                           for p in systems.iter("property")
                                           if p.text and p.get("value") is not None}
    fraction = [v for k, v in sysprops.items() if k.endswith("/" + Declared.propeller_fraction)]
    if fraction and not 0.0 <= fraction[0] <= 1.0:
        raise AircraftLoadError(f"aircraft file {xml}: */{Declared.propeller_fraction} must be in [0, 1]")
    propeller = ({k: _by_suffix(props, s, xml) for k, s in (
        ("disk_area_m2", Declared.propeller_disk_area_m2), ("C_prop", Declared.propeller_c),
        ("k_motor_mps", Declared.propeller_k_motor_mps))} if fraction else {})
    thrust = Thrust(T_max_N=_by_suffix(props, Declared.thrust_max_n, xml),
                    propeller_fraction=fraction[0] if fraction else 0.0, **propeller)
    full = None
    if systems is not None:
        for p in systems.iter("property"):
            if p.text and p.text.strip().endswith(Declared.fidelity_full) and p.get("value") is not None:
                full = float(p.get("value"))
    if full is None:
        raise AircraftLoadError(f"aircraft file {xml}: no '*/{Declared.fidelity_full}' switch declared")
    planet_el = els.get("planet")
    planet = None
    if planet_el is not None:
        a = _number(planet_el, "semimajor_axis", "length", xml)
        b = _number(planet_el, "semiminor_axis", "length", xml)
        if a != b:
            raise AircraftLoadError(f"aircraft file {xml}: the in-house model needs a spherical planet")
        rot = planet_el.find("rotation_rate")
        planet = Planet(radius_m=a,
                        GM_m3ps2=xml_value_si(float(planet_el.find("GM").text),
                                              planet_el.find("GM").get("unit"), "GM"),
                        rotation_radps=(0.0 if rot is None
                                        else xml_value_si(float(rot.text), rot.get("unit"), "rate")),
                        J2=float(planet_el.findtext("J2", "0")))
    cg = _location(_named(mb, "CG"), xml)
    arp = _location(_named(metrics, "AERORP"), xml)
    ext = els.get("external_reactions")
    force = None if ext is None else ext.find("force")
    tp = (_location(force.find("location"), xml) if force is not None and force.find("location") is not None
          else cg)
    balance = Balance(empty=mass, empty_cg_m=cg, payload_kg=payload_kg, payload_m=payload_m or cg,
                      aero_rp_m=arp, thrust_point_m=tp)
    return Airframe(name=xml.stem, xml_path=str(xml), fidelity="full" if full else "paper",
                    geometry=geometry, mass=balance.mass_properties(), aero=aero, limits=limits,
                    thrust=thrust, planet=planet, balance=balance)


def _named(el: ET.Element | None, name: str) -> ET.Element | None:
    if el is None:
        return None
    return next((loc for loc in el.findall("location") if loc.get("name") == name), None)


def _location(el: ET.Element | None, xml: Path) -> tuple[float, float, float]:
    """A <location> in the structural frame [m] (0 where absent)."""
    if el is None:
        return (0.0, 0.0, 0.0)
    unit = el.get("unit", "IN")
    return tuple(xml_value_si(float(el.findtext(a, "0")), unit, "length") for a in ("x", "y", "z"))


def paper_model_name(aircraft: str) -> str:
    """The model name of an airframe's paper-equivalent level (``maraal`` ->
    ``maraal_paper``)."""
    return aircraft if aircraft.endswith("_paper") else f"{aircraft}_paper"


#: the airframes' fidelity levels (the one definition): 'full', the aircraft's own JSBSim
#: model, and 'paper', its paper-equivalent model ``<name>_paper`` (Eqs. 1-24)
FIDELITIES: tuple[str, ...] = ("full", "paper")


def load_airframe(aircraft: str | os.PathLike = "maraal", *, fidelity: str = "paper",
                  root: str | os.PathLike | None = None) -> Airframe:
    """The airframe's parameters for the in-house model. ``fidelity='paper'`` reads the
    paper-equivalent model (``<name>_paper``), the one the in-house physics reproduces."""
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity: must be 'paper' or 'full', got {fidelity!r}")
    name = str(aircraft)
    if fidelity == "paper" and os.sep not in name and not name.endswith(".xml"):
        name = paper_model_name(name)
    return _load(str(aircraft_xml(name, root)))
