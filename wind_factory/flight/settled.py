"""The truth labels of a segment detector: the *settled* part of each straight leg
(`settled_mask`), and the kind of every sample (`kind_labels`).

A leg's settled part starts ``SETTLE_S`` after the aircraft has finished the turn onto the
leg (true ground track within ``TRACK_TOL_DEG`` of the leg's and true bank within
``BANK_TOL_DEG``, both averaged over ``SMOOTH_S`` within the leg) and lasts to the leg's end. It is
defined from the mission and the noise-free truth only, and does not depend on the
turbulence intensity (a threshold on airspeed or altitude errors would). ``SETTLE_S``
is the time the autopilot needs, in calm air, to bring airspeed within 0.5 m/s and the
altitude or climb rate to the leg's after the turn (measured on the default mission:
`tests/test_flight_autopilot.py` checks that the label's calm-air errors are within
those bounds). The first leg needs no settling when the flight starts on its track (it
starts trimmed for it). Legs whose settled part would be shorter than ``MIN_SETTLED_S`` get none.

Kinds (`kind_labels`, the log's ``mission_kind``): ``straight`` where settled; a *steady
turn* where the true bank, averaged over ``SMOOTH_S``, is at least ``TURN_BANK_DEG`` and
changes by less than ``TURN_BANK_RATE_DPS``, for at least ``MIN_TURN_S``; such a run on an
orbit leg that sweeps 360 deg of true heading or more is ``orbit``, any other is ``turn``;
everything else ``manoeuvre`` (roll-in and roll-out, captures). In an orbit in wind the bank
varies with the ground speed around the circle (5-20 deg at 25 m/s in 8 m/s of wind on the
default radius): slowly, well inside the bank-rate bound.
"""

from __future__ import annotations

import numpy as np

TRACK_TOL_DEG = 3.0
BANK_TOL_DEG = 5.0
SMOOTH_S = 2.0
SETTLE_S = 10.0
MIN_SETTLED_S = 10.0
TURN_BANK_DEG = 3.0
TURN_BANK_RATE_DPS = 3.0
MIN_TURN_S = 5.0
KINDS = ("straight", "orbit", "turn", "manoeuvre")


def moving_average(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over n samples (edges: over what there is)."""
    if n <= 1:
        return x.astype(float)
    k = np.ones(n)
    num = np.convolve(x, k, mode="same")
    den = np.convolve(np.ones_like(x, dtype=float), k, mode="same")
    return num / den


def settled_mask(time_s: np.ndarray, leg_index: np.ndarray, leg_track_rad: np.ndarray,
                 true_v_n: np.ndarray, true_v_e: np.ndarray, true_phi: np.ndarray,
                 rate_hz: float) -> np.ndarray:
    """Boolean mask of the settled samples (see the module docstring)."""
    n = max(1, int(round(SMOOTH_S * rate_hz)))
    track = np.arctan2(true_v_e, true_v_n)
    err = (track - leg_track_rad + np.pi) % (2 * np.pi) - np.pi
    out = np.zeros(time_s.shape, dtype=bool)
    for leg in np.unique(leg_index):
        idx = np.flatnonzero(leg_index == leg)
        # averaged within the leg: a window across its start would mix the leg before (on its
        # own track, error 0) into the error of a reversal (180 deg), whose sines cancel
        # (average the error's sine: a wrapped angle must not average to nonsense)
        err_s = np.degrees(np.arcsin(np.clip(moving_average(np.sin(err[idx]), n), -1, 1)))
        phi_s = np.degrees(moving_average(true_phi[idx], n))
        ahead = moving_average(np.cos(err[idx]), n) > 0.0      # not 180 deg off
        ok = np.flatnonzero((np.abs(err_s) < TRACK_TOL_DEG) & (np.abs(phi_s) < BANK_TOL_DEG) & ahead)
        if not ok.size:
            continue
        # the flight starts trimmed for its first leg: nothing to settle there
        t_start = time_s[idx[ok[0]]] + (0.0 if leg == leg_index[0] and ok[0] == 0 else SETTLE_S)
        t_end = time_s[idx[-1]]
        if t_end - t_start < MIN_SETTLED_S:
            continue
        out[idx] = time_s[idx] >= t_start
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def kind_labels(time_s: np.ndarray, settled: np.ndarray, true_phi: np.ndarray, true_psi: np.ndarray,
                on_orbit_leg: np.ndarray, leg_index: np.ndarray, rate_hz: float) -> np.ndarray:
    """The kind of every sample (see the module docstring): an array of str."""
    n = max(1, int(round(SMOOTH_S * rate_hz)))
    phi_s = np.degrees(moving_average(true_phi, n))
    bank_rate = np.gradient(phi_s, time_s) if len(time_s) > 1 else np.zeros_like(phi_s)
    steady = (np.abs(phi_s) >= TURN_BANK_DEG) & (np.abs(moving_average(bank_rate, n)) < TURN_BANK_RATE_DPS)
    steady &= ~np.asarray(settled, bool)
    out = np.full(time_s.shape, "manoeuvre", dtype=object)
    out[np.asarray(settled, bool)] = "straight"
    heading = np.unwrap(true_psi)
    for i0, i1 in _runs(steady):
        # a run does not cross legs: each leg's part is labelled on its own
        for leg in np.unique(leg_index[i0:i1]):
            idx = i0 + np.flatnonzero(leg_index[i0:i1] == leg)
            j0, j1 = idx[0], idx[-1] + 1
            if time_s[j1 - 1] - time_s[j0] < MIN_TURN_S:
                continue
            swept = abs(heading[j1 - 1] - heading[j0])
            out[j0:j1] = "orbit" if (on_orbit_leg[j0] and swept >= 2 * np.pi) else "turn"
    return out.astype(str)
