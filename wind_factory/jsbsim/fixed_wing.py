"""Whether the loaded model is a powered fixed-wing airplane this package can trim, read
from the airframe: its engines and thrusters, its wing area, its gas cells, its FCS."""

from __future__ import annotations

import math
from pathlib import Path

from ..xmlfiles import read_xml_or_none
from .engines import EngineInfo, propulsion_info
from .fdmexec import suspended
from .properties import P, get
from .state import set_controls


def fixed_wing_problem(fdm, engines: list[EngineInfo] | None = None) -> str | None:
    """Why the loaded model is not a powered fixed-wing airplane this package can trim
    (a one-line reason), or None."""
    if engines is None:
        engines = propulsion_info(fdm)
    if not engines:
        return "it has no engine (a glider, a balloon or a ballistic body): a trim needs a throttle"
    rotors = [e for e in engines if e.thruster == "rotor"]
    if rotors:
        return f"its thrusters are rotors (a rotorcraft: {rotors[0].name})"
    rockets = [e for e in engines if e.kind == "rocket"]
    if rockets:
        return f"it flies on rocket engines ({rockets[0].name}): no steady thrust to trim with"
    pitch = [abs(get(fdm, P.engine(e.index, "pitch-angle-rad"))) for e in engines]
    if all(p > math.radians(45.0) for p in pitch):
        return (f"its thrust points up (thrusters pitched {math.degrees(max(pitch)):.0f} deg: a "
                f"multirotor or VTOL), not along the flight path")
    wing_area = fdm[P.wing_area.name]
    if not wing_area > 1.0:
        return (f"it has no wing (wing area {wing_area:g} ft^2: a multirotor?), and a fixed-wing "
                f"trim needs one")
    root = read_xml_or_none(Path(fdm.get_full_aircraft_path()) / f"{fdm.get_model_name()}.xml")
    if root is not None and root.find("buoyant_forces") is not None:
        return "it is lighter than air (gas cells): an airship or balloon, not a fixed-wing airplane"
    # the throttle command must move every engine's throttle (p51d's and f22's FCS take it
    # from elsewhere; f16's maps it to 0..2, afterburner above 1: fine)
    pos = []
    for cmd in (0.2, 0.7):
        set_controls(fdm, elevator_cmd=0.0, aileron_cmd=0.0, rudder_cmd=0.0, throttle=cmd)
        with suspended(fdm):
            fdm.run()
        pos.append([get(fdm, P.engine_fcs(e.index, "throttle-pos-norm")) for e in engines])
    set_controls(fdm, elevator_cmd=0.0, aileron_cmd=0.0, rudder_cmd=0.0, throttle=0.0)
    if any(abs(b - a) < 0.05 for a, b in zip(*pos, strict=True)):
        return (f"its flight control system does not pass {P.throttle_cmd.name} to the engines "
                f"(throttle positions {', '.join(f'{p:g}' for p in pos[1])} at command 0.7, "
                f"{', '.join(f'{p:g}' for p in pos[0])} at 0.2)")
    return None
