"""Missions: straight legs of ground track, airspeed, altitude or climb rate and duration,
flown in order and joined by the turns the autopilot makes between them.

A mission file is TOML::

    name = "box"                 # optional
    start_altitude_m = 150.0     # optional: the altitude the flight starts at
    [[leg]]
    track_deg = 0.0              # ground track, clockwise from north [deg]
    airspeed_mps = 25.0          # true airspeed [m/s]
    altitude_m = 150.0           # hold this altitude [m ASL] ...
    duration_s = 60.0
    [[leg]]
    track_deg = 90.0
    airspeed_mps = 25.0
    climb_rate_mps = 2.0         # ... or climb (descend when < 0) at this rate [m/s]
    duration_s = 40.0
    [[leg]]                      # neither: hold the altitude the legs before planned
    track_deg = 180.0
    airspeed_mps = 25.0
    duration_s = 60.0

A leg of ``kind = "orbit"`` flies a circle instead of a track::

    [[leg]]
    kind = "orbit"
    radius_m = 300.0             # optional: default the smallest the wind allows (below)
    direction = "cw"             # "cw" (turning right, default) or "ccw"
    airspeed_mps = 25.0
    altitude_m = 150.0
    duration_s = 600.0
    track_deg = 0.0              # optional: the track the flight starts on (first leg only)

The circle's centre lies one radius to the side of where the leg starts (to the right of
the ground track then for cw, to the left for ccw), so the aircraft starts on it. The
default radius (`default_orbit_radius`) is the smallest the airframe flies at 80 % of its
bank limit at the highest ground speed the set wind gives, R = Vg_max^2 / (g tan(0.8
phi_max)) with Vg_max = V + |w_h|; a radius needing more than the bank limit there
(`check_orbit_radius`) is refused. Bundled missions: `loiter_mission` (one orbit for the
duration) and `survey_mission` (straight legs of ~20 s, alternately on a track and its
reverse, joined by the autopilot's 180-deg turns).

Each leg starts when the one before ends (the turn to its track belongs to it). The
planned altitude of a leg's start is where the previous leg planned to end: a climb leg
ends ``climb_rate_mps x duration_s`` higher; a level leg without ``altitude_m`` holds its
planned start. Errors are `MissionError` (a ValueError) with one line naming the file,
the leg and the problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..errors import InputError
from ..fileio import NOT_VALID_TOML, read_toml

#: the envelope a leg may ask for (the paper's is 20-35 m/s, 100-2000 m, |gamma| <= 10 deg)
ALTITUDE_RANGE_M = (10.0, 10000.0)
MAX_CLIMB_ANGLE_DEG = 15.0


class MissionError(InputError):
    """A mission that cannot be flown as written (one line)."""


LEG_KINDS = ("straight", "orbit")
DIRECTIONS = {"cw": 1, "ccw": -1}
G0 = 9.80665
#: the fraction of the bank limit the default orbit radius is sized for
ORBIT_BANK_FRACTION = 0.8


@dataclass(frozen=True)
class Leg:
    """One leg. ``altitude_m`` is the altitude held (None on a climb leg);
    ``climb_rate_mps`` the rate flown (0 on a level leg). An orbit leg (``kind='orbit'``)
    has ``radius_m`` (None: the default for the flight's wind) and ``direction`` (+1 cw,
    -1 ccw); its ``track_rad`` is only the track a flight starting on it is trimmed for."""
    track_rad: float
    airspeed_mps: float
    duration_s: float
    altitude_m: float | None = None
    climb_rate_mps: float = 0.0
    kind: str = "straight"
    radius_m: float | None = None
    direction: int = 1

    @property
    def level(self) -> bool:
        return self.altitude_m is not None

    @property
    def track_deg(self) -> float:
        return math.degrees(self.track_rad)


@dataclass(frozen=True)
class Mission:
    name: str
    legs: tuple[Leg, ...]
    start_altitude_m: float

    @property
    def duration_s(self) -> float:
        return sum(leg.duration_s for leg in self.legs)

    def leg_starts_s(self) -> list[float]:
        out, t = [], 0.0
        for leg in self.legs:
            out.append(t)
            t += leg.duration_s
        return out

    def rotated(self, angle_rad: float) -> "Mission":
        """The same mission with every track turned by ``angle_rad`` (clockwise)."""
        legs = tuple(replace(leg, track_rad=(leg.track_rad + angle_rad) % (2 * math.pi)) for leg in self.legs)
        return replace(self, legs=legs)

    def cycled(self, duration_s: float) -> "Mission":
        """Legs repeated in order (the last one cut short) until ``duration_s``; a mission of
        one orbit leg keeps flying that orbit (its duration becomes ``duration_s``)."""
        if duration_s <= 0:
            raise MissionError(f"duration must be > 0 s, got {duration_s:g}")
        if len(self.legs) == 1 and self.legs[0].kind == "orbit":
            return replace(self, legs=(replace(self.legs[0], duration_s=float(duration_s)),))
        legs: list[Leg] = []
        t = 0.0
        while t < duration_s - 1e-9:
            for leg in self.legs:
                if t >= duration_s - 1e-9:
                    break
                d = min(leg.duration_s, duration_s - t)
                legs.append(replace(leg, duration_s=d))
                t += d
        return replace(self, legs=tuple(legs))


def _number(raw: Mapping[str, Any], key: str, where: str) -> float:
    v = raw[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise MissionError(f"{where}: {key} must be a finite number, got {v!r}")
    return float(v)


LEG_KEYS = ("track_deg", "airspeed_mps", "duration_s", "altitude_m", "climb_rate_mps", "kind", "radius_m",
            "direction")


def _orbit_keys(raw: Mapping[str, Any], where: str) -> dict[str, Any]:
    kind = raw.get("kind", "straight")
    if kind not in LEG_KINDS:
        raise MissionError(f"{where}: kind must be one of {', '.join(LEG_KINDS)}, got {kind!r}")
    if kind == "straight":
        extra = sorted(set(raw) & {"radius_m", "direction"})
        if extra:
            raise MissionError(f"{where}: {', '.join(extra)} belong to an orbit leg (kind = \"orbit\")")
        return {"kind": kind}
    if "climb_rate_mps" in raw:
        raise MissionError(f"{where}: an orbit leg holds an altitude (climb_rate_mps is for straight legs)")
    direction = raw.get("direction", "cw")
    if direction not in DIRECTIONS:
        raise MissionError(f"{where}: direction must be cw or ccw, got {direction!r}")
    out: dict[str, Any] = {"kind": kind, "direction": DIRECTIONS[direction]}
    if "radius_m" in raw:
        r = _number(raw, "radius_m", where)
        if r <= 0:
            raise MissionError(f"{where}: radius_m must be > 0, got {r:g}")
        out["radius_m"] = r
    return out


def leg_from_mapping(raw: Mapping[str, Any], where: str) -> dict[str, Any]:
    unknown = sorted(set(raw) - set(LEG_KEYS))
    if unknown:
        raise MissionError(f"{where}: unknown key(s) {', '.join(unknown)} (a leg has {', '.join(LEG_KEYS)})")
    orbit = _orbit_keys(raw, where)
    raw = {k: v for k, v in raw.items() if k not in ("kind", "radius_m", "direction")}
    if orbit["kind"] == "orbit":
        raw.setdefault("track_deg", 0.0)
    for key in ("track_deg", "airspeed_mps", "duration_s"):
        if key not in raw:
            raise MissionError(f"{where}: missing {key}")
    if "altitude_m" in raw and "climb_rate_mps" in raw:
        raise MissionError(f"{where}: give altitude_m (hold) or climb_rate_mps (climb), not both")
    out = {k: _number(raw, k, where) for k in LEG_KEYS if k in raw}
    if out["airspeed_mps"] <= 0:
        raise MissionError(f"{where}: airspeed_mps must be > 0, got {out['airspeed_mps']:g}")
    if out["duration_s"] <= 0:
        raise MissionError(f"{where}: duration_s must be > 0, got {out['duration_s']:g}")
    climb = out.get("climb_rate_mps", 0.0)
    if abs(climb) > out["airspeed_mps"] * math.sin(math.radians(MAX_CLIMB_ANGLE_DEG)):
        raise MissionError(f"{where}: climb_rate_mps {climb:g} is steeper than {MAX_CLIMB_ANGLE_DEG:g} deg "
                           f"at {out['airspeed_mps']:g} m/s")
    out.update(orbit)
    return out


def build_mission(raw_legs: Sequence[Mapping[str, Any]], *, name: str = "mission",
                  start_altitude_m: float | None = None, where: str = "mission") -> Mission:
    """A `Mission` from leg mappings (the TOML keys), with planned altitudes resolved."""
    if not raw_legs:
        raise MissionError(f"{where}: no legs (add [[leg]] tables)")
    parsed = [leg_from_mapping(r, f"{where}: leg {i}") for i, r in enumerate(raw_legs)]
    if start_altitude_m is None:
        start_altitude_m = parsed[0].get("altitude_m")
        if start_altitude_m is None:
            raise MissionError(f"{where}: leg 0 climbs: give start_altitude_m or leg 0's altitude_m")
    h = float(start_altitude_m)
    legs = []
    for i, p in enumerate(parsed):
        climb = p.get("climb_rate_mps", 0.0)
        if "climb_rate_mps" in p and climb != 0.0:
            alt = None
            h_end = h + climb * p["duration_s"]
        else:
            alt = p.get("altitude_m", h)
            h_end = alt
            climb = 0.0
        for value in (h, h_end):
            if not ALTITUDE_RANGE_M[0] <= value <= ALTITUDE_RANGE_M[1]:
                raise MissionError(f"{where}: leg {i}: planned altitude {value:.0f} m is outside "
                                   f"{ALTITUDE_RANGE_M[0]:g}-{ALTITUDE_RANGE_M[1]:g} m")
        legs.append(Leg(track_rad=math.radians(p["track_deg"]) % (2 * math.pi),
                        airspeed_mps=p["airspeed_mps"], duration_s=p["duration_s"], altitude_m=alt,
                        climb_rate_mps=climb, kind=p["kind"], radius_m=p.get("radius_m"),
                        direction=p.get("direction", 1)))
        h = h_end
    return Mission(name=name, legs=tuple(legs), start_altitude_m=float(start_altitude_m))


def load_mission(path: str | Path) -> Mission:
    """Read a mission TOML file (see the module docstring)."""
    path = Path(path)
    raw = read_toml(path, error=MissionError, where=f"mission file {path}", messages=NOT_VALID_TOML,
                    require_file=True)
    unknown = sorted(set(raw) - {"name", "start_altitude_m", "leg"})
    if unknown:
        raise MissionError(f"mission file {path}: unknown key(s) {', '.join(unknown)} "
                           f"(a mission has name, start_altitude_m and [[leg]] tables)")
    legs = raw.get("leg", [])
    if not isinstance(legs, list) or not all(isinstance(x, dict) for x in legs):
        raise MissionError(f"mission file {path}: 'leg' must be an array of tables ([[leg]])")
    start = raw.get("start_altitude_m")
    if start is not None:
        start = _number(raw, "start_altitude_m", f"mission file {path}")
    return build_mission(legs, name=str(raw.get("name", path.stem)), start_altitude_m=start,
                         where=f"mission file {path}")


#: The default mission: nine straight legs at nine tracks (0-300 deg in 30-60 deg steps),
#: five level, two climbing and two descending, 22-30 m/s, 150-240 m ASL (the terrain is
#: at sea level, so this is AGL too: a small UAV's altitude, below the 1000 ft where
#: MIL-F-8785C's low-altitude turbulence model ends). Turns between legs of 60-180 deg.
DEFAULT_LEGS: tuple[dict[str, float], ...] = (
    {"track_deg": 0.0, "airspeed_mps": 25.0, "altitude_m": 150.0, "duration_s": 60.0},
    {"track_deg": 60.0, "airspeed_mps": 25.0, "climb_rate_mps": 2.0, "duration_s": 45.0},
    {"track_deg": 120.0, "airspeed_mps": 28.0, "duration_s": 60.0},
    {"track_deg": 180.0, "airspeed_mps": 28.0, "climb_rate_mps": -2.0, "duration_s": 45.0},
    {"track_deg": 240.0, "airspeed_mps": 22.0, "duration_s": 60.0},
    {"track_deg": 300.0, "airspeed_mps": 25.0, "climb_rate_mps": 1.5, "duration_s": 40.0},
    {"track_deg": 30.0, "airspeed_mps": 30.0, "duration_s": 60.0},
    {"track_deg": 150.0, "airspeed_mps": 25.0, "climb_rate_mps": -1.5, "duration_s": 40.0},
    {"track_deg": 270.0, "airspeed_mps": 25.0, "duration_s": 60.0},
)


def default_mission() -> Mission:
    return build_mission(DEFAULT_LEGS, name="default")


def loiter_mission(duration_s: float = 600.0, *, airspeed_mps: float = 25.0, altitude_m: float = 150.0,
                   radius_m: float | None = None, direction: str = "cw") -> Mission:
    """One orbit leg for the whole flight (radius None: the default for the flight's wind)."""
    leg = {"kind": "orbit", "airspeed_mps": airspeed_mps, "altitude_m": altitude_m, "duration_s": duration_s,
           "direction": direction, "track_deg": 0.0}
    if radius_m is not None:
        leg["radius_m"] = radius_m
    return build_mission([leg], name="loiter")


#: survey legs: ~20 s straight after the 180-deg turn that starts each leg (the autopilot
#: turns at its 25-deg bank limit: about 17 s for 180 deg at 25 m/s)
SURVEY_STRAIGHT_S = 20.0


def survey_mission(n_legs: int = 12, *, airspeed_mps: float = 25.0, altitude_m: float = 150.0,
                   track_deg: float = 0.0, max_bank_rad: float = math.radians(25.0)) -> Mission:
    """Straight legs alternately on ``track_deg`` and its reverse, each ~`SURVEY_STRAIGHT_S`
    after its 180-deg turn (the first leg has no turn)."""
    turn_s = math.pi * airspeed_mps / (G0 * math.tan(max_bank_rad))
    legs = [{"track_deg": (track_deg + 180.0 * (i % 2)) % 360.0, "airspeed_mps": airspeed_mps,
             "altitude_m": altitude_m, "duration_s": SURVEY_STRAIGHT_S + (turn_s if i else 0.0)}
            for i in range(n_legs)]
    return build_mission(legs, name="survey")


BUNDLED = {"default": default_mission, "loiter": loiter_mission, "survey": survey_mission}


def resolve_mission(arg: str) -> Mission:
    """A bundled mission ('default', 'loiter', 'survey') or a path to a TOML mission file."""
    return BUNDLED[arg]() if arg in BUNDLED else load_mission(arg)


def default_orbit_radius(airspeed_mps: float, wind_h_mps: float, max_bank_rad: float) -> float:
    """The smallest radius flown at `ORBIT_BANK_FRACTION` of the bank limit at the highest
    ground speed V + |w_h|: Vg_max^2 / (g tan(0.8 phi_max))."""
    vg = airspeed_mps + abs(wind_h_mps)
    return vg * vg / (G0 * math.tan(ORBIT_BANK_FRACTION * max_bank_rad))


def check_orbit_radius(leg: Leg, wind_h_mps: float, max_bank_rad: float, where: str = "mission") -> None:
    """`MissionError` (one line) when the leg's circle needs more than the bank limit at the
    highest ground speed the wind gives."""
    if leg.kind != "orbit" or leg.radius_m is None:
        return
    vg = leg.airspeed_mps + abs(wind_h_mps)
    need = math.atan(vg * vg / (G0 * leg.radius_m))
    if need > max_bank_rad:
        r_min = vg * vg / (G0 * math.tan(max_bank_rad))
        raise MissionError(f"{where}: orbit radius {leg.radius_m:g} m cannot be flown in "
                           f"{abs(wind_h_mps):.1f} m/s of wind at {leg.airspeed_mps:g} m/s: it needs "
                           f"{math.degrees(need):.0f} deg of bank "
                           f"(limit {math.degrees(max_bank_rad):.0f} deg; at least {r_min:.0f} m)")


def with_orbit_radii(mission: Mission, wind_h_mps: float, max_bank_rad: float) -> Mission:
    """Orbit legs without a radius get the default for this wind; every radius checked."""
    legs = []
    for i, leg in enumerate(mission.legs):
        if leg.kind == "orbit" and leg.radius_m is None:
            leg = replace(leg, radius_m=default_orbit_radius(leg.airspeed_mps, wind_h_mps, max_bank_rad))
        check_orbit_radius(leg, wind_h_mps, max_bank_rad, where=f"mission {mission.name}: leg {i}")
        legs.append(leg)
    return replace(mission, legs=tuple(legs))
