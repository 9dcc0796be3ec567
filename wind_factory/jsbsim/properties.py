"""The typed registry of every JSBSim property wind-factory reads or writes (`P`), with the
factor that turns JSBSim's value into SI, and `get` / `put` / `has`.

No property name is written anywhere else in the repository (a test greps for them); engine
properties are indexed through `P.engine` (``propulsion/engine[i]/LEAF``) and
`P.engine_fcs` (``fcs/LEAF[i]``), whose leaves are typed too. Imports nothing from
``jsbsim``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from .units import (
    FT_TO_M,
    G0_FPS2,
    LB_TO_KG,
    LBF_TO_N,
    LBFFT_TO_NM,
    PSF_TO_PA,
    RANKINE_TO_K,
    SLUG_TO_KG,
    SLUGFT2_TO_KGM2,
    SLUGFT3_TO_KGM3,
)


@dataclass(frozen=True)
class Prop:
    """A JSBSim property: its name, the factor from JSBSim's unit to SI, what it holds."""
    name: str
    to_si: float
    doc: str


#: leaves of ``propulsion/engine[i]/``: (to SI, meaning)
ENGINE_LEAVES: dict[str, tuple[float, str]] = {
    "propeller-rpm": (1.0, "propeller speed [rpm]"),
    "blade-angle": (1.0, "propeller blade angle [deg]"),
    "constant-speed-mode": (1.0, "1: the governor sets the blade angle, 0: manual pitch"),
    "thrust-lbs": (LBF_TO_N, "thrust along the thruster axis [N]"),
    "pitch-angle-rad": (1.0, "thruster mounting pitch [rad]"),
    "n1": (1.0, "turbine N1 [%]"),
    "n2": (1.0, "turbine N2 [%]"),
    "thruster/rpm": (1.0, "thruster speed [rpm]"),
}
#: leaves of ``fcs/LEAF[i]`` (the per-engine commands and positions): (to SI, meaning)
ENGINE_FCS_LEAVES: dict[str, tuple[float, str]] = {
    "throttle-cmd-norm": (1.0, "throttle command [0, 1]"),
    "throttle-pos-norm": (1.0, "throttle position [0, 1]"),
    "mixture-cmd-norm": (1.0, "mixture command [0, 1] (piston, turboprop)"),
    "advance-cmd-norm": (1.0, "propeller lever [0, 1] (constant-speed governor RPM)"),
    "advance-pos-norm": (1.0, "propeller lever position [0, 1]"),
}


class P:
    """Typed list of every JSBSim property wind-factory reads or writes."""
    # initial conditions
    ic_h = Prop("ic/h-sl-ft", FT_TO_M, "geometric altitude above sea level [m]")
    ic_lat = Prop("ic/lat-geod-deg", 1.0, "geodetic latitude [deg]")
    ic_lon = Prop("ic/long-gc-deg", 1.0, "longitude [deg]")
    ic_phi = Prop("ic/phi-rad", 1.0, "roll [rad]")
    ic_theta = Prop("ic/theta-rad", 1.0, "pitch [rad]")
    ic_psi = Prop("ic/psi-true-rad", 1.0, "heading [rad]")
    ic_u = Prop("ic/u-fps", FT_TO_M, "earth-relative body velocity x [m/s]")
    ic_v = Prop("ic/v-fps", FT_TO_M, "earth-relative body velocity y [m/s]")
    ic_w = Prop("ic/w-fps", FT_TO_M, "earth-relative body velocity z [m/s]")
    ic_vn = Prop("ic/vn-fps", FT_TO_M, "ground velocity north [m/s]")
    ic_ve = Prop("ic/ve-fps", FT_TO_M, "ground velocity east [m/s]")
    ic_vd = Prop("ic/vd-fps", FT_TO_M, "ground velocity down [m/s]")
    ic_vt = Prop("ic/vt-fps", FT_TO_M, "true airspeed [m/s]")
    ic_p = Prop("ic/p-rad_sec", 1.0, "roll rate [rad/s]")
    ic_q = Prop("ic/q-rad_sec", 1.0, "pitch rate [rad/s]")
    ic_r = Prop("ic/r-rad_sec", 1.0, "yaw rate [rad/s]")
    ic_wind_mag = Prop("ic/vw-mag-fps", FT_TO_M, "IC wind magnitude (kept 0: unusable, see notes)")
    ic_wind_dir = Prop("ic/vw-dir-deg", 1.0, "IC wind direction (kept 0)")
    ic_wind_n = Prop("ic/vw-north-fps", FT_TO_M, "IC wind north (read-only) [m/s]")
    ic_wind_e = Prop("ic/vw-east-fps", FT_TO_M, "IC wind east (read-only) [m/s]")
    ic_wind_d = Prop("ic/vw-down-fps", FT_TO_M, "IC wind down (read-only) [m/s]")
    # wind carried in the gusts: survives run_ic() and the trim
    gust_n = Prop("atmosphere/gust-north-fps", FT_TO_M, "steady wind north [m/s]")
    gust_e = Prop("atmosphere/gust-east-fps", FT_TO_M, "steady wind east [m/s]")
    gust_d = Prop("atmosphere/gust-down-fps", FT_TO_M, "steady wind down [m/s]")
    wind_n_total = Prop("atmosphere/total-wind-north-fps", FT_TO_M, "total wind north [m/s]")
    wind_e_total = Prop("atmosphere/total-wind-east-fps", FT_TO_M, "total wind east [m/s]")
    wind_d_total = Prop("atmosphere/total-wind-down-fps", FT_TO_M, "total wind down [m/s]")
    # the atmosphere's steady wind: JSBSim derives it from the IC (zero by intent, but
    # FGInitialCondition leaves ~1e-14 ft/s of round-off; evaluate() zeroes it after run_ic());
    # a flight writes its steady wind here (the turbulence axes follow it, `psiw`)
    wind_n_ic = Prop("atmosphere/wind-north-fps", FT_TO_M, "steady wind north (IC-derived in trims) [m/s]")
    wind_e_ic = Prop("atmosphere/wind-east-fps", FT_TO_M, "steady wind east (IC-derived in trims) [m/s]")
    wind_d_ic = Prop("atmosphere/wind-down-fps", FT_TO_M, "steady wind down (IC-derived in trims) [m/s]")
    psiw = Prop("atmosphere/psiw-rad", 1.0, "direction the steady wind blows toward [rad]")
    # turbulence (time-domain flights)
    turb_type = Prop("atmosphere/turb-type", 1.0, "0 none, 3 Milspec (Dryden), 4 Tustin (Dryden)")
    turb_w20 = Prop("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps", FT_TO_M,
                    "MIL-F-8785C wind speed at 20 ft AGL (sets the low-altitude intensity) [m/s]")
    turb_severity = Prop("atmosphere/turbulence/milspec/severity", 1.0,
                         "MIL-F-8785C probability-of-exceedance curve index 0-7 (0: off)")
    turb_n = Prop("atmosphere/turb-north-fps", FT_TO_M, "turbulence north [m/s]")
    turb_e = Prop("atmosphere/turb-east-fps", FT_TO_M, "turbulence east [m/s]")
    turb_d = Prop("atmosphere/turb-down-fps", FT_TO_M, "turbulence down [m/s]")
    turb_p = Prop("atmosphere/p-turb-rad_sec", 1.0, "rotational turbulence, body p [rad/s]")
    turb_q = Prop("atmosphere/q-turb-rad_sec", 1.0, "rotational turbulence, body q [rad/s]")
    turb_r = Prop("atmosphere/r-turb-rad_sec", 1.0, "rotational turbulence, body r [rad/s]")
    turb_seed = Prop("atmosphere/randomseed", 1.0, "seed of the turbulence's own generator")
    # controls
    elevator_cmd = Prop("fcs/elevator-cmd-norm", 1.0, "elevator command [-1, 1]")
    aileron_cmd = Prop("fcs/aileron-cmd-norm", 1.0, "aileron command [-1, 1]")
    rudder_cmd = Prop("fcs/rudder-cmd-norm", 1.0, "rudder command [-1, 1]")
    pitch_trim_cmd = Prop("fcs/pitch-trim-cmd-norm", 1.0, "pitch trim command")
    roll_trim_cmd = Prop("fcs/roll-trim-cmd-norm", 1.0, "roll trim command")
    yaw_trim_cmd = Prop("fcs/yaw-trim-cmd-norm", 1.0, "yaw trim command")
    elevator_pos = Prop("fcs/elevator-pos-rad", 1.0, "elevator deflection [rad]")
    aileron_pos = Prop("fcs/left-aileron-pos-rad", 1.0, "aileron deflection [rad]")
    rudder_pos = Prop("fcs/rudder-pos-rad", 1.0, "rudder deflection [rad]")
    throttle_cmd = Prop("fcs/throttle-cmd-norm", 1.0, "throttle command of engine 0 [0, 1]")
    throttle_pos = Prop("fcs/throttle-pos-norm", 1.0, "throttle position of engine 0 [0, 1]")
    # state outputs
    u = Prop("velocities/u-fps", FT_TO_M, "earth-relative body velocity x [m/s]")
    v = Prop("velocities/v-fps", FT_TO_M, "earth-relative body velocity y [m/s]")
    w = Prop("velocities/w-fps", FT_TO_M, "earth-relative body velocity z [m/s]")
    vn = Prop("velocities/v-north-fps", FT_TO_M, "ground velocity north [m/s]")
    ve = Prop("velocities/v-east-fps", FT_TO_M, "ground velocity east [m/s]")
    vd = Prop("velocities/v-down-fps", FT_TO_M, "ground velocity down [m/s]")
    p = Prop("velocities/p-rad_sec", 1.0, "roll rate [rad/s]")
    q = Prop("velocities/q-rad_sec", 1.0, "pitch rate [rad/s]")
    r = Prop("velocities/r-rad_sec", 1.0, "yaw rate [rad/s]")
    vt = Prop("velocities/vt-fps", FT_TO_M, "true airspeed [m/s]")
    alpha = Prop("aero/alpha-rad", 1.0, "angle of attack [rad]")
    beta = Prop("aero/beta-rad", 1.0, "sideslip [rad]")
    phi = Prop("attitude/phi-rad", 1.0, "roll [rad]")
    theta = Prop("attitude/theta-rad", 1.0, "pitch [rad]")
    psi = Prop("attitude/psi-rad", 1.0, "heading [rad]")
    gamma = Prop("flight-path/gamma-rad", 1.0, "ground-referenced flight-path angle [rad]")
    h = Prop("position/h-sl-ft", FT_TO_M, "geometric altitude [m]")
    # accelerations (earth-relative, body axes)
    udot = Prop("accelerations/udot-ft_sec2", FT_TO_M, "[m/s^2]")
    vdot = Prop("accelerations/vdot-ft_sec2", FT_TO_M, "[m/s^2]")
    wdot = Prop("accelerations/wdot-ft_sec2", FT_TO_M, "[m/s^2]")
    pdot = Prop("accelerations/pdot-rad_sec2", 1.0, "[rad/s^2]")
    qdot = Prop("accelerations/qdot-rad_sec2", 1.0, "[rad/s^2]")
    rdot = Prop("accelerations/rdot-rad_sec2", 1.0, "[rad/s^2]")
    alphadot = Prop("aero/alphadot-rad_sec", 1.0, "[rad/s]")
    alpha_max = Prop("aero/alpha-max-rad", 1.0, "top of the airframe's <alphalimits> [rad]")
    alpha_min = Prop("aero/alpha-min-rad", 1.0, "bottom of the airframe's <alphalimits> [rad]")
    betadot = Prop("aero/betadot-rad_sec", 1.0, "[rad/s]")
    # forces and moments (body axes)
    fx_aero = Prop("forces/fbx-aero-lbs", LBF_TO_N, "[N]")
    fy_aero = Prop("forces/fby-aero-lbs", LBF_TO_N, "[N]")
    fz_aero = Prop("forces/fbz-aero-lbs", LBF_TO_N, "[N]")
    l_aero = Prop("moments/l-aero-lbsft", LBFFT_TO_NM, "[N m]")
    m_aero = Prop("moments/m-aero-lbsft", LBFFT_TO_NM, "[N m]")
    n_aero = Prop("moments/n-aero-lbsft", LBFFT_TO_NM, "[N m]")
    fx_ext = Prop("forces/fbx-external-lbs", LBF_TO_N, "external forces x (Maraal's thrust) [N]")
    fx_prop = Prop("forces/fbx-prop-lbs", LBF_TO_N, "propulsion force x [N]")
    # atmosphere
    rho = Prop("atmosphere/rho-slugs_ft3", SLUGFT3_TO_KGM3, "density [kg/m^3]")
    temperature = Prop("atmosphere/T-R", RANKINE_TO_K, "temperature [K]")
    pressure = Prop("atmosphere/P-psf", PSF_TO_PA, "pressure [Pa]")
    sound_speed = Prop("atmosphere/a-fps", FT_TO_M, "speed of sound [m/s]")
    gravity = Prop("accelerations/gravity-ft_sec2", FT_TO_M, "gravity [m/s^2]")
    # load factors (body axes, g units): specific force = (Nx, Ny, -Nz) g0
    nx = Prop("accelerations/Nx", G0_FPS2 * FT_TO_M, "specific force x [m/s^2]")
    ny = Prop("accelerations/Ny", G0_FPS2 * FT_TO_M, "specific force y [m/s^2]")
    nz = Prop("accelerations/Nz", -G0_FPS2 * FT_TO_M, "specific force z (down positive) [m/s^2]")
    # airframe: geometry and mass as JSBSim loaded them
    wing_area = Prop("metrics/Sw-sqft", FT_TO_M ** 2, "wing area [m^2]")
    wing_span = Prop("metrics/bw-ft", FT_TO_M, "wing span [m]")
    chord = Prop("metrics/cbarw-ft", FT_TO_M, "mean aerodynamic chord [m]")
    mass = Prop("inertia/mass-slugs", SLUG_TO_KG, "[kg]")
    ixx = Prop("inertia/ixx-slugs_ft2", SLUGFT2_TO_KGM2, "[kg m^2]")
    iyy = Prop("inertia/iyy-slugs_ft2", SLUGFT2_TO_KGM2, "[kg m^2]")
    izz = Prop("inertia/izz-slugs_ft2", SLUGFT2_TO_KGM2, "[kg m^2]")
    ixz = Prop("inertia/ixz-slugs_ft2", SLUGFT2_TO_KGM2,
               "JSBSim's <ixz> (minus the integral of x z dm) [kg m^2]")
    cg_x = Prop("inertia/cg-x-in", 0.0254, "CG, structural frame x (aft) [m]")
    cg_z = Prop("inertia/cg-z-in", 0.0254, "CG, structural frame z (up) [m]")
    # the payload point mass (the airframe's first <pointmass>), set at run time to move the
    # mass, CG and inertia (airframe randomisation, wind_factory/randomise)
    payload_mass = Prop("inertia/pointmass-weight-lbs[0]", LB_TO_KG, "payload point mass [kg]")
    payload_x = Prop("inertia/pointmass-location-X-inches[0]", 0.0254, "payload, structural x (aft) [m]")
    payload_z = Prop("inertia/pointmass-location-Z-inches[0]", 0.0254, "payload, structural z (up) [m]")
    # propulsion
    set_running = Prop("propulsion/set-running", 1.0, "-1: start all engines")
    magneto_cmd = Prop("propulsion/magneto_cmd", 1.0, "piston magnetos (3: both)")
    fuel_freeze = Prop("propulsion/fuel_freeze", 1.0, "1: no fuel burnt")
    # simulation
    trim_mode = Prop("simulation/do_simple_trim", 1.0, "run JSBSim's trim in this mode")
    sim_seed = Prop("simulation/randomseed", 1.0, "seed of the FDM's generator (sensors, Culp)")
    sim_time = Prop("simulation/sim-time-sec", 1.0, "simulation time [s]")
    integrators = tuple(Prop(f"simulation/integrator/{x}", 1.0, "integrator type (0: none)") for x in
                        ("rate/rotational", "rate/translational", "position/rotational",
                         "position/translational"))
    # Maraal's own (aircraft/maraal/aerodynamics.xml)
    maraal_k_induced = Prop("aero/maraal/k-induced", 1.0, "Maraal's induced-drag factor k")

    @staticmethod
    @functools.lru_cache(maxsize=256)
    def engine(i: int, leaf: str) -> Prop:
        """``propulsion/engine[i]/LEAF`` for a leaf of `ENGINE_LEAVES`."""
        to_si, doc = ENGINE_LEAVES[leaf]
        return Prop(f"propulsion/engine[{int(i)}]/{leaf}", to_si, f"engine {int(i)}: {doc}")

    @staticmethod
    @functools.lru_cache(maxsize=256)
    def engine_fcs(i: int, leaf: str) -> Prop:
        """``fcs/LEAF[i]`` for a leaf of `ENGINE_FCS_LEAVES`."""
        to_si, doc = ENGINE_FCS_LEAVES[leaf]
        return Prop(f"fcs/{leaf}[{int(i)}]", to_si, f"engine {int(i)}: {doc}")

    @staticmethod
    def parameter(path: str) -> Prop:
        """An airframe parameter set at run time (`wind_factory.randomise`): a property the
        airframe declares (``maraal/aero/CD0``, already SI by the declaration's convention),
        or one of `PAYLOAD`'s names, JSBSim's point-mass properties."""
        return PAYLOAD.get(path) or Prop(path, 1.0, f"declared airframe parameter {path}")

    @staticmethod
    def declared(airframe: str, suffix: str) -> Prop:
        """A property an airframe declares for the in-house model (`Declared`), as JSBSim
        holds it: under the airframe's own prefix (``maraal/limits/elevator-max-rad``)."""
        return Prop(f"{airframe}/{suffix}", 1.0, f"{airframe}'s declared {suffix}")


class Declared:
    """Suffixes of the properties an airframe file declares (``<property value=...>``) for the
    in-house model; `wind_factory.model.airframe` finds each by suffix in the XML files."""
    elevator_max_rad = "limits/elevator-max-rad"
    aileron_max_rad = "limits/aileron-max-rad"
    rudder_max_rad = "limits/rudder-max-rad"
    thrust_max_n = "thrust/max-N"
    fidelity_full = "fidelity/full"
    # the thrust-law family (aircraft/maraal/thrust.xml, wind_factory.model.propulsion)
    propeller_fraction = "thrust/propeller-fraction"
    propeller_disk_area_m2 = "propeller/disk-area-m2"
    propeller_c = "propeller/C-prop"
    propeller_k_motor_mps = "propeller/k-motor-mps"

    @staticmethod
    def aero(coefficient: str) -> str:
        """An aerodynamic coefficient (an `AeroCoefficients` field): ``aero/CL0``,
        ``aero/oswald-e``."""
        return "aero/" + coefficient.replace("_", "-")


#: wind-factory's names of the payload's parameters (SI; the airframe randomisation's keys)
#: -> JSBSim's properties of the airframe's first point mass
PAYLOAD: dict[str, Prop] = {"payload/mass-kg": P.payload_mass, "payload/x-m": P.payload_x,
                            "payload/z-m": P.payload_z}

ACCELERATIONS = (P.udot, P.vdot, P.wdot, P.pdot, P.qdot, P.rdot)


def get(fdm, prop: Prop) -> float:
    """Read a property in SI."""
    return fdm[prop.name] * prop.to_si


def put(fdm, prop: Prop, value_si: float) -> None:
    """Write a property given in SI."""
    fdm[prop.name] = value_si / prop.to_si


def has(fdm, prop: Prop, *, manager=None) -> bool:
    """Whether the loaded model has the property (``manager``: the FDM's property manager,
    when the caller holds it already)."""
    return (manager or fdm.get_property_manager()).hasNode(prop.name)
