"""The autopilot: what a small fixed-wing autopilot (PX4 fixed-wing, ArduPlane) flies, in
Python, writing JSBSim's normalised commands at every time step.

Loops (Beard & McLain, *Small Unmanned Aircraft*, 2012, ch. 6, successive loop closure):

- **roll**: aileron = s_a (kp_phi (phi_c - phi) + ki_phi int(phi_c - phi) - kd_phi p);
- **course**: phi_c = kp_chi (chi_c - chi) + ki_chi int(chi_c - chi), bank limited to
  ``max_bank_rad``; chi is the GNSS ground track atan2(v_e, v_n), so a crosswind gives a
  crab, not a track error (the integrator only runs within 10 deg of the track);
- **pitch**: elevator = s_e (kp_theta (theta_c - theta) - kd_theta q);
- **altitude / climb rate**: hdot_c = clip(k_h (h_c - h), +-max_climb) on a level leg, the
  leg's climb rate on a climb leg; then either
  - ``longitudinal='classic'``: theta_c = theta_ff + PI(hdot_c - hdot) and throttle =
    throttle_ff + PI(V_c - V) (+ the thrust a climb needs), or
  - ``longitudinal='tecs'``: a TECS-like split (Lambregts; PX4's and ArduPlane's TECS):
    throttle drives the specific total-energy rate error (hdot/V + Vdot/g), pitch the
    energy-balance error (hdot/V - Vdot/g), both PI;
- **orbit guidance** (orbit legs): the L1 loiter law of PX4's fixed-wing position
  controller (``ECL_L1_Pos_Controller::navigate_loiter``; S. Park, J. Deyst, J. How, "A New
  Nonlinear Guidance Logic for Trajectory Tracking", AIAA GNC 2004): a lateral acceleration
  command from the ground velocity and the position about the circle's centre, a PD on the
  radial error plus the centripetal term v_t^2 / R of the ground-relative tangential speed
  (so the wind is accounted for through the ground velocity, as in PX4's later NPFG,
  T. Stastny and R. Siegwart, "On Flying Backwards: Preventing Run-away of Small, Low-speed,
  Fixed-wing UAVs in Strong Winds", IROS 2019), switching to the L1 capture of the centre
  when far outside; bank command atan(a / g), bank-limited. Period 20 s and damping 0.75:
  PX4's ``FW_L1_PERIOD`` and ``FW_L1_DAMPING`` defaults;
- **yaw**: a yaw damper on r - r_turn (r_turn = g sin(phi) cos(theta) / V, the coordinated
  turn rate) and turn coordination by an integrator that drives the lateral specific force
  (the accelerometer's "ball") to zero, as ArduPlane's yaw controller does: beta stays
  near 0 without a sideslip vane.

- **backlash inverse**: a control path with a dead width (an actuator's hysteresis, measured
  on the model by `linearize`: c172x's elevator has 0.05 rad, ~0.1 of its command) gets half
  the width added in the direction its command moves, so the surface goes where the loop
  asks; without it the pitch loop's integrators drive a limit cycle through the backlash
  (c172x: +-0.25 m/s of climb rate). Maraal has none: its commands are unchanged.

The gains are not hand tuned numbers: `design_gains` turns closed-loop targets (natural
frequencies, damping ratios, bandwidth separations, documented in `DesignTargets`) into
gains with B&M's formulas (their Eqs. 6.7-6.12, 6.14, 6.20-6.24, 6.37-6.41) using
derivatives measured on the JSBSim model itself at the trim the flight starts from
(`wind_factory.flight.linearize`). Gains that act through a control surface are scheduled
with dynamic pressure (qbar_ref / qbar, from measured airspeed and barometric altitude),
as ArduPlane scales its surface gains with airspeed. The flying state the autopilot
receives is the simulator's (a perfect state estimate): real autopilots fly on their
EKF's estimates, whose errors (0.1-0.3 m/s, ~1 deg) are small next to the turbulence the
loops reject. The sensor noise profiles apply to the log, not to the loops.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from ..model.atmosphere import G0_MPS2

LONGITUDINAL_MODES = ("classic", "tecs")


@dataclass(frozen=True)
class DesignTargets:
    """Closed-loop targets the gains are designed for (B&M ch. 6 names in brackets).

    roll: closed-loop bandwidth 6 rad/s [omega_n_phi], damping 0.9; course bandwidth 1/8 of
    roll's [W_chi], damping 0.9; pitch: half the elevator authority at a 10 deg pitch error,
    damping 0.7; climb-rate loop bandwidth 1/12 of pitch's [W_h]; airspeed loop 0.4 rad/s,
    damping 0.9; TECS integrators with a 3 s time constant, airspeed errors removed with a 3 s
    time constant (at most 1.5 m/s^2);
    yaw damper adds 2 /s of yaw damping;
    the ball is centred with a 1.5 s time constant. Limits: bank 25 deg, pitch -15..+20 deg,
    climb 3 m/s on altitude capture.
    """
    roll_omega: float = 6.0
    roll_damping: float = 0.9
    course_separation: float = 8.0
    course_damping: float = 0.9
    pitch_authority: float = 0.5
    pitch_error_max_rad: float = math.radians(10.0)
    pitch_damping: float = 0.7
    climb_separation: float = 12.0
    climb_damping: float = 0.9
    airspeed_omega: float = 0.4
    airspeed_damping: float = 0.9
    tecs_time_constant_s: float = 3.0
    speed_time_constant_s: float = 3.0
    max_speed_rate_mps2: float = 1.5
    yaw_damping_added: float = 2.0
    ball_time_constant_s: float = 1.5
    altitude_gain: float = 0.25
    max_bank_rad: float = math.radians(25.0)
    max_pitch_rad: float = math.radians(20.0)
    min_pitch_rad: float = math.radians(-15.0)
    max_climb_mps: float = 3.0


@dataclass(frozen=True)
class Linearization:
    """Derivatives of the JSBSim model at a trim (per unit of normalised command for the
    controls): roll L_p [1/s], L_da [rad/s^2]; pitch M_q [1/s], M_alpha [1/s^2], M_de
    [rad/s^2]; yaw N_r [1/s], N_beta [1/s^2], N_dr [rad/s^2]; side force Y_beta, Y_dr
    [m/s^2]; speed X_u [1/s], X_dt [m/s^2]; and the trim itself. ``*_backlash``: the dead
    width of each control path (hysteresis of its actuator) [normalised command],
    `wind_factory.jsbsim.actuators`."""
    L_p: float
    L_da: float
    M_q: float
    M_alpha: float
    M_de: float
    N_r: float
    N_beta: float
    N_dr: float
    Y_beta: float
    Y_dr: float
    X_u: float
    X_dt: float
    airspeed_mps: float
    qbar_pa: float
    alpha_rad: float
    theta_rad: float
    elevator_cmd: float
    aileron_cmd: float
    rudder_cmd: float
    throttle: float
    elevator_backlash: float = 0.0
    aileron_backlash: float = 0.0
    rudder_backlash: float = 0.0


@dataclass(frozen=True)
class AutopilotGains:
    """Gains at the reference dynamic pressure ``qbar_ref_pa``; commands normalised.
    ``s_*``: +1 or -1, the sign of a surface's effect; ``backlash_*``: the dead width the
    backlash inverse adds across (elevator, aileron, rudder) [normalised command]."""
    kp_phi: float
    ki_phi: float
    kd_phi: float
    kp_chi: float
    ki_chi: float
    kp_theta: float
    kd_theta: float
    theta_dc: float
    kp_hdot: float
    ki_hdot: float
    kp_v: float
    ki_v: float
    kp_te: float
    ki_te: float
    kp_bal: float
    ki_bal: float
    speed_time_constant_s: float
    max_speed_rate_mps2: float
    k_yaw: float
    ki_ball: float
    k_h: float
    climb_throttle: float
    s_a: float
    s_e: float
    qbar_ref_pa: float
    v_ref_mps: float
    max_bank_rad: float
    max_pitch_rad: float
    min_pitch_rad: float
    max_climb_mps: float
    theta_trim: float
    elevator_trim: float
    aileron_trim: float
    rudder_trim: float
    throttle_trim: float
    backlash_e: float = 0.0
    backlash_a: float = 0.0
    backlash_r: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


def design_gains(lin: Linearization, t: DesignTargets = DesignTargets()) -> AutopilotGains:
    """B&M successive loop closure on the measured derivatives (see the module docstring)."""
    V = lin.airspeed_mps
    # roll: phi = a2 / (s (s + a1)) delta_a with a1 = -L_p, a2 = |L_da|. The closed loop
    # s^2 + (a1 + a2 kd) s + a2 kp gets its slower pole at roll_omega: a wing with strong
    # roll damping (a1 > 2 zeta w) needs no kd and kp = w (a1 - w) / a2 (real poles at w and
    # a1 - w); otherwise B&M 6.7-6.8 (kp = w^2 / a2, kd = (2 zeta w - a1) / a2).
    a1, a2 = -lin.L_p, abs(lin.L_da)
    w_phi = t.roll_omega
    if a1 >= 2 * t.roll_damping * w_phi:
        kp_phi, kd_phi = w_phi * (a1 - w_phi) / a2, 0.0
    else:
        kp_phi, kd_phi = w_phi ** 2 / a2, (2 * t.roll_damping * w_phi - a1) / a2
    ki_phi = 0.1 * kp_phi
    # course (B&M 6.12): kp = 2 zeta w V/g, ki = w^2 V/g
    w_chi = w_phi / t.course_separation
    kp_chi = 2 * t.course_damping * w_chi * V / G0_MPS2
    ki_chi = w_chi ** 2 * V / G0_MPS2
    # pitch: a_theta1 = -M_q, a_theta2 = -M_alpha, a_theta3 = |M_de|
    b1, b2, b3 = -lin.M_q, -lin.M_alpha, abs(lin.M_de)
    kp_theta = t.pitch_authority / t.pitch_error_max_rad
    w_theta = math.sqrt(max(b2 + kp_theta * b3, 1e-6))
    kd_theta = max(0.0, (2 * t.pitch_damping * w_theta - b1) / b3)
    theta_dc = kp_theta * b3 / (b2 + kp_theta * b3)
    # climb rate from pitch: at low frequency hdot ~ K theta_c with K = V theta_dc; a PI
    # theta_c = (kp + ki/s)(hdot_c - hdot) with K kp = 1/2 and its zero at w_h
    w_h = w_theta / t.climb_separation
    K = V * theta_dc
    kp_hdot = 0.5 / K
    ki_hdot = w_h * kp_hdot
    # airspeed from throttle (B&M 6.37-6.38): a_V1 = -X_u, a_V2 = X_dt
    av1, av2 = -lin.X_u, max(lin.X_dt, 1e-6)
    kp_v = max(0.0, (2 * t.airspeed_damping * t.airspeed_omega - av1) / av2)
    ki_v = t.airspeed_omega ** 2 / av2
    # TECS: throttle changes the specific total-energy rate by c = X_dt / g per unit, pitch
    # the balance by theta_dc per rad. Each PI has c kp = 1 (an error is halved at once)
    # and its integrator removes the rest with time constant tau: ki = 2 / (c tau).
    c_te = av2 / G0_MPS2
    kp_te = 1.0 / c_te
    ki_te = 2.0 / (c_te * t.tecs_time_constant_s)
    kp_bal = 1.0 / theta_dc
    ki_bal = 2.0 / (theta_dc * t.tecs_time_constant_s)
    # yaw damper: rdot = (N_r + N_dr k) r; k = -D / N_dr adds D of damping
    k_yaw = -t.yaw_damping_added / lin.N_dr if lin.N_dr != 0 else 0.0
    # ball: side force per unit rudder with the yaw moment balanced (quasi-static)
    g_fy = lin.Y_dr - lin.Y_beta * lin.N_dr / lin.N_beta if lin.N_beta != 0 else lin.Y_dr
    ki_ball = -1.0 / (t.ball_time_constant_s * g_fy) if g_fy != 0 else 0.0
    return AutopilotGains(
        kp_phi=kp_phi, ki_phi=ki_phi, kd_phi=kd_phi, kp_chi=kp_chi, ki_chi=ki_chi,
        kp_theta=kp_theta, kd_theta=kd_theta, theta_dc=theta_dc, kp_hdot=kp_hdot, ki_hdot=ki_hdot,
        kp_v=kp_v, ki_v=ki_v, kp_te=kp_te, ki_te=ki_te, kp_bal=kp_bal, ki_bal=ki_bal,
        speed_time_constant_s=t.speed_time_constant_s, max_speed_rate_mps2=t.max_speed_rate_mps2,
        k_yaw=k_yaw, ki_ball=ki_ball, k_h=t.altitude_gain, climb_throttle=G0_MPS2 / (V * av2),
        s_a=math.copysign(1.0, lin.L_da), s_e=math.copysign(1.0, lin.M_de),
        qbar_ref_pa=lin.qbar_pa, v_ref_mps=V, max_bank_rad=t.max_bank_rad,
        max_pitch_rad=t.max_pitch_rad, min_pitch_rad=t.min_pitch_rad, max_climb_mps=t.max_climb_mps,
        theta_trim=lin.theta_rad, elevator_trim=lin.elevator_cmd, aileron_trim=lin.aileron_cmd,
        rudder_trim=lin.rudder_cmd, throttle_trim=lin.throttle,
        backlash_e=lin.elevator_backlash, backlash_a=lin.aileron_backlash, backlash_r=lin.rudder_backlash)


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class Measured:
    """What the loops read (SI, rad): airspeed, ground velocity NED, attitude, rates,
    altitude, air density (from the barometric altitude), lateral specific force."""
    airspeed: float
    v_n: float
    v_e: float
    v_d: float
    phi: float
    theta: float
    psi: float
    p: float
    q: float
    r: float
    h: float
    rho: float
    f_y: float
    pos_n: float = 0.0
    pos_e: float = 0.0


@dataclass(frozen=True)
class Orbit:
    """A circle to fly: centre north/east [m], radius [m], direction +1 cw / -1 ccw."""
    centre_n_m: float
    centre_e_m: float
    radius_m: float
    direction: int


@dataclass(frozen=True)
class Target:
    track_rad: float
    airspeed_mps: float
    altitude_m: float | None
    climb_rate_mps: float
    orbit: Orbit | None = None


L1_PERIOD_S = 20.0      # PX4 FW_L1_PERIOD default
L1_DAMPING = 0.75       # PX4 FW_L1_DAMPING default


def l1_loiter_accel(m: Measured, orbit: Orbit, period_s: float = L1_PERIOD_S,
                    damping: float = L1_DAMPING) -> float:
    """Lateral acceleration command [m/s^2, positive right] of PX4's L1 loiter (see the
    module docstring), from the position and ground velocity."""
    vg_n, vg_e = m.v_n, m.v_e
    vg = max(math.hypot(vg_n, vg_e), 0.1)
    d_n, d_e = m.pos_n - orbit.centre_n_m, m.pos_e - orbit.centre_e_m
    dist = math.hypot(d_n, d_e)
    u_n, u_e = (d_n / dist, d_e / dist) if dist > 1e-6 else (1.0, 0.0)
    k_l1 = 4.0 * damping * damping
    l1_dist = damping * period_s / math.pi * vg
    xtrack_vel_center = u_n * vg_e - u_e * vg_n          # 2-D cross product (NED: x north, y east)
    ltrack_vel_center = -(u_n * vg_n + u_e * vg_e)
    eta = _clip(math.atan2(xtrack_vel_center, ltrack_vel_center), -math.pi / 2, math.pi / 2)
    a_center = k_l1 * vg * vg / l1_dist * math.sin(eta)
    xtrack_vel_circle = -ltrack_vel_center
    xtrack_err_circle = dist - orbit.radius_m
    omega = 2.0 * math.pi / period_s
    a_pd = xtrack_err_circle * omega * omega + xtrack_vel_circle * 2.0 * damping * omega
    tangent_vel = xtrack_vel_center * orbit.direction
    if tangent_vel < 0.0:
        a_pd = max(a_pd, 0.0)
    a_centripetal = tangent_vel * tangent_vel / max(0.5 * orbit.radius_m, orbit.radius_m + xtrack_err_circle)
    a_circle = orbit.direction * (a_pd + a_centripetal)
    capture = xtrack_err_circle > 0.0 and ((orbit.direction > 0 and a_center < a_circle)
                                           or (orbit.direction < 0 and a_center > a_circle))
    return a_center if capture else a_circle


class Autopilot:
    """The loops of the module docstring with their integrator states (the only state)."""

    def __init__(self, gains: AutopilotGains, *, longitudinal: str = "tecs") -> None:
        if longitudinal not in LONGITUDINAL_MODES:
            raise ValueError(f"longitudinal must be one of {LONGITUDINAL_MODES}, got {longitudinal!r}")
        self.g = gains
        self.mode = longitudinal
        self.i_phi = self.i_chi = self.i_hdot = self.i_v = self.i_te = self.i_bal = 0.0
        self.i_ball = gains.rudder_trim
        self.i_hdot = 0.0
        self._v_prev: float | None = None
        self._vdot = 0.0
        self._u_prev: list[float | None] = [None, None, None]     # backlash inverse: last command,
        self._u_dir = [0.0, 0.0, 0.0]                             # and its direction of motion

    def _past_backlash(self, i: int, u: float, width: float) -> float:
        """The command that moves a surface behind a dead width ``width`` to ``u``: u plus half
        the width in the direction u last moved (a backlash inverse: G. Tao and P. V.
        Kokotovic, "Adaptive control of systems with backlash", Automatica 29(2), 1993; at a
        reversal the command crosses the width at once). Width 0: u itself."""
        if width == 0.0:
            return u
        prev = self._u_prev[i]
        if prev is not None and u != prev:
            self._u_dir[i] = 1.0 if u > prev else -1.0
        self._u_prev[i] = u
        return _clip(u + 0.5 * width * self._u_dir[i], -1.0, 1.0)

    def update(self, m: Measured, target: Target, dt: float) -> tuple[float, float, float, float]:
        """(elevator, aileron, rudder, throttle) commands for the next step."""
        g = self.g
        V = max(m.airspeed, 1.0)
        qbar = 0.5 * m.rho * V * V
        sched = _clip(g.qbar_ref_pa / qbar, 0.33, 3.0)
        # ---- lateral: course -> bank -> aileron
        v_h = math.hypot(m.v_n, m.v_e)
        chi = math.atan2(m.v_e, m.v_n)
        e_chi = _wrap(target.track_rad - chi)
        vg_scale = max(v_h, 5.0) / g.v_ref_mps
        if target.orbit is not None:
            phi_c = _clip(math.atan(l1_loiter_accel(m, target.orbit) / G0_MPS2), -g.max_bank_rad,
                          g.max_bank_rad)
            self.i_chi = 0.0
        else:
            phi_c_raw = vg_scale * (g.kp_chi * e_chi + g.ki_chi * self.i_chi)
            phi_c = _clip(phi_c_raw, -g.max_bank_rad, g.max_bank_rad)
            if abs(e_chi) < math.radians(10.0) and phi_c == phi_c_raw:
                self.i_chi += e_chi * dt
        e_phi = phi_c - m.phi
        da_raw = g.aileron_trim + g.s_a * sched * (g.kp_phi * e_phi + g.ki_phi * self.i_phi - g.kd_phi * m.p)
        da = _clip(da_raw, -1.0, 1.0)
        if da == da_raw:
            self.i_phi += e_phi * dt
        # ---- yaw: damper on r - r_turn, integrator centring the ball
        r_turn = G0_MPS2 * math.sin(m.phi) * math.cos(m.theta) / V
        dr_raw = self.i_ball + sched * g.k_yaw * (m.r - r_turn)
        dr = _clip(dr_raw, -1.0, 1.0)
        if dr == dr_raw:
            self.i_ball += sched * g.ki_ball * m.f_y * dt
        # ---- longitudinal
        hdot = -m.v_d
        if target.altitude_m is not None:
            hdot_c = _clip(g.k_h * (target.altitude_m - m.h), -g.max_climb_mps, g.max_climb_mps)
        else:
            hdot_c = target.climb_rate_mps
        e_v = target.airspeed_mps - V
        if self._v_prev is None:
            self._v_prev = V
        a = dt / (dt + 0.5)   # airspeed derivative, 0.5 s low-pass
        self._vdot += a * ((V - self._v_prev) / dt - self._vdot)
        self._v_prev = V
        if self.mode == "classic":
            theta_raw = g.theta_trim + g.kp_hdot * (hdot_c - hdot) + g.ki_hdot * self.i_hdot
            theta_c = _clip(theta_raw, g.min_pitch_rad, g.max_pitch_rad)
            if theta_c == theta_raw:
                self.i_hdot += (hdot_c - hdot) * dt
            thr_raw = (g.throttle_trim + g.climb_throttle * hdot_c * (g.v_ref_mps / V) + g.kp_v * e_v
                       + g.ki_v * self.i_v)
            thr = _clip(thr_raw, 0.0, 1.0)
            if thr == thr_raw:
                self.i_v += e_v * dt
        else:
            vdot_c = _clip(e_v / g.speed_time_constant_s, -g.max_speed_rate_mps2, g.max_speed_rate_mps2)
            e_te = (hdot_c - hdot) / V + (vdot_c - self._vdot) / G0_MPS2
            e_bal = (hdot_c - hdot) / V - (vdot_c - self._vdot) / G0_MPS2
            thr_raw = (g.throttle_trim + g.climb_throttle * hdot_c * (g.v_ref_mps / V)
                       + g.kp_te * e_te + g.ki_te * self.i_te)
            thr = _clip(thr_raw, 0.0, 1.0)
            if thr == thr_raw:
                self.i_te += e_te * dt
            theta_raw = g.theta_trim + g.kp_bal * e_bal + g.ki_bal * self.i_bal
            theta_c = _clip(theta_raw, g.min_pitch_rad, g.max_pitch_rad)
            if theta_c == theta_raw:
                self.i_bal += e_bal * dt
        e_theta = theta_c - m.theta
        de = _clip(g.elevator_trim + g.s_e * sched * (g.kp_theta * e_theta - g.kd_theta * m.q), -1.0, 1.0)
        return (self._past_backlash(0, de, g.backlash_e), self._past_backlash(1, da, g.backlash_a),
                self._past_backlash(2, dr, g.backlash_r), thr)
