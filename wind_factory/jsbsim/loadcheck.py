"""Does JSBSim load this aircraft? Run in a fresh interpreter (JSBSim chatters on stdout and
may abort the process on a bad file):

    python -m wind_factory.jsbsim.loadcheck ROOT AIRCRAFT_DIR NAME ENGINE_DIR SYSTEMS_DIR

prints `OK`, or `ERROR` and JSBSim's reason, and exits 0 or 3
(`wind_factory.factory.aircraft.check_jsbsim_loads` runs it and reads the answer, and
remembers a pass by the files' hash: `wind_factory.factory.loadcache`).
"""

from __future__ import annotations

import sys

import jsbsim

OK = "JSBSIM-LOAD-OK"
ERROR = "JSBSIM-LOAD-ERROR"


def main(argv: list[str] | None = None) -> int:
    root, acdir, name, engine, systems = (sys.argv[1:] if argv is None else argv)[:5]
    fdm = jsbsim.FGFDMExec(root, None)
    fdm.set_debug_level(0)
    try:
        ok = fdm.load_model_with_paths(name, acdir, engine, systems, False)
    except Exception as e:
        print(f"{ERROR}:", str(e).strip().splitlines()[-1] if str(e).strip() else type(e).__name__)
        return 3
    if not ok:
        print(f"{ERROR}: load_model returned False")
        return 3
    print(OK)
    return 0


if __name__ == "__main__":
    sys.exit(main())
