"""Flight simulation benchmark: simulated seconds per wall second on one core (x real
time) with the autopilot and the sensor noise on, side by side with the same JSBSim
flight stepped bare (no autopilot, no logging) from the same trim.

    python benchmarks/bench_flight.py [--duration 470] [--turbulence light] [--noise typical]

Target (issue 12): >= 100x real time per core with the autopilot and sensors on.
Timings on a shared machine vary with its load; the ratio to the bare loop, measured in
the same run, does less.
"""

import argparse
import json
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

from wind_factory.flight import turbulence as turb  # noqa: E402
from wind_factory.flight.fleet import fly_one  # noqa: E402
from wind_factory.flight.simulate import FlightConfig, Simulator, model_name, step_layout  # noqa: E402
from wind_factory.jsbsim.flight import FlightFDM  # noqa: E402
from wind_factory.jsbsim.state import Commands, InitialState  # noqa: E402


def bare(sim: Simulator, cfg: FlightConfig, duration: float) -> float:
    trim = sim.initial_trim(cfg)
    n_sub, dt = step_layout(cfg.rate_hz)
    f = FlightFDM(model_name(cfg.aircraft, cfg.fidelity), dt_s=dt)
    ic = InitialState(cfg.mission.start_altitude_m, cfg.latitude_deg, cfg.longitude_deg, trim.phi_rad,
                      trim.theta_rad, trim.psi_rad, u_b_mps=trim.u_b_mps, v_b_mps=trim.v_b_mps,
                      w_b_mps=trim.w_b_mps)
    commands = Commands(trim.elevator_cmd, trim.aileron_cmd, trim.rudder_cmd, trim.throttle)
    f.start(ic, commands, cfg.wind_ned_mps, turb.setting(cfg.turbulence), turbulence_seed=1, sim_seed=1)
    t0 = time.perf_counter()
    for _ in range(int(duration / dt)):
        f.run()
    return duration / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None,
                    help="seconds to fly (default: the default mission, 470 s)")
    ap.add_argument("--turbulence", default="light")
    ap.add_argument("--noise", default="typical")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", default=None, help="also write the figures printed here to this file")
    a = ap.parse_args()
    sim = Simulator()
    cfg = FlightConfig(wind_ned_mps=(3.0, -4.0, 0.3), turbulence=a.turbulence, noise=a.noise,
                       duration_s=a.duration)
    duration = cfg.flown_mission().duration_s
    fly_one(sim, cfg)                                # warm up (trim solver, imports)
    full, bare_x = [], []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        fly_one(sim, cfg)
        full.append(duration / (time.perf_counter() - t0))
        bare_x.append(bare(sim, cfg, duration))
    best_full, best_bare = max(full), max(bare_x)
    print(f"flight: {duration:.0f} s of the default mission, turbulence {a.turbulence}, "
          f"noise {a.noise}, 50 Hz log")
    print(f"  with autopilot + log + sensors: {best_full:7.0f}x real time (best of {a.repeats}; all: "
          f"{', '.join(f'{x:.0f}' for x in full)})")
    print(f"  bare JSBSim steps, same flight: {best_bare:7.0f}x real time")
    print(f"  ratio (ours / bare): {best_full / best_bare:.2f}; target >= 100x real time per core: "
          f"{'met' if best_full >= 100 else 'MISSED'}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"duration_s": duration, "turbulence": a.turbulence, "noise": a.noise,
                       "repeats": a.repeats, "x_real_time": best_full, "x_real_time_all": full,
                       "bare_x_real_time": best_bare, "target_x_real_time": 100, "met": best_full >= 100},
                      fh, indent=2)


if __name__ == "__main__":
    main()
