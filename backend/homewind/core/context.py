"""What every method of one GNSS-loss instant shares (DESIGN §5, §6.1): the return context.

A :class:`ReturnContext` holds the forward record cut at t0, the resolved scenario, the
drone's knowledge at t0 (frozen wind estimate ŵ with its own calibration k_belief, the
dead-reckoned position P̂0, the last GNSS fix), the truth the simulator flies it in (the
return wind series, k_true, the true start) and the limits of the run (cruise and maximum
air speed, T_max, rescue altitude, step horizon). ``core.plan`` builds it; ``core.simulator``
packs many of them into one batch. Units: SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from homewind.core import budget
from homewind.core.kernel import G_MIN_MS
from homewind.core.loss import ForwardRecord
from homewind.core.scenario import Scenario

CRUISE_FLOOR_MS = 3.0  # [m/s] turn 1's cruise rule: at least this ground speed (DESIGN §5)
MOVING_CRUISE_MS = 1.0  # [m/s] turn 1's cruise rule: "moving" for the median forward ground speed
AIRFRAME_CRUISE_FRACTION = 0.9  # DESIGN §6.1: straight-line methods cruise at 0.9·u_max
MAX_T_MAX_S = 86_400.0  # [s] the default T_max never exceeds a day (the field's own upper bound)


@dataclass(frozen=True)
class ReturnContext:
    """One loss instant, ready to fly.

    ``v_f``, ``a_f`` (N, 2) [m/s] forward step velocities and airflow; ``w_hat`` (2,) [m/s]
    frozen wind estimate at t0 with calibration ``k`` (the belief's k before its per-draw
    error); ``a_hat`` (2,) [m/s] the same weighted mean of the airflow, so the estimate with
    another calibration k' is ``w_hat + (k' − k)·a_hat``; ``k_true`` the calibration of the
    simulated wind and sensor; ``cruise`` [m/s] cruise speed V (ground speed under turn 1's
    rule, air speed under the airframe rule); ``u_max`` [m/s]; ``r_home`` [m]; ``dt`` [s];
    ``believed`` (2,) [m] P̂0 dead-reckoned; ``fix`` (2,) [m] the GNSS position at t0 (or
    P̂0 without GNSS); ``wind_base`` (H, 2) [m/s] the return wind before γ, Δθ and gusts,
    per return step (held at its last value beyond H); ``recorded_steps`` steps of
    ``wind_base`` that come from the log after t0 (0 unless ``recorded``); ``t_max`` [s];
    ``h_rescue`` [m]; ``steps_straight`` the step horizon of straight-line methods.
    """

    rec: ForwardRecord
    scenario: Scenario
    v_f: np.ndarray
    a_f: np.ndarray
    w_hat: np.ndarray
    a_hat: np.ndarray
    k: float
    k_true: float
    cruise: float
    u_max: float
    r_home: float
    dt: float
    believed: np.ndarray
    fix: np.ndarray
    wind_base: np.ndarray
    recorded_steps: int
    t_max: float
    h_rescue: float
    steps_straight: int

    @property
    def has_airflow(self) -> bool:
        return self.rec.has_airflow


def cruise_speed(rec: ForwardRecord, u_max: float) -> float:
    """Turn 1's rule: median forward ground speed while moving (> 1 m/s), clipped to [3 m/s, u_max] [m/s]."""
    speed = np.hypot(rec.v_north, rec.v_east)
    moving = speed[speed > MOVING_CRUISE_MS]
    v = float(np.median(moving)) if moving.size else CRUISE_FLOOR_MS
    return float(np.clip(v, CRUISE_FLOOR_MS, max(CRUISE_FLOOR_MS, u_max)))


def frozen_wind(rec: ForwardRecord, window_s: float = 30.0, k: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(ŵ, ā) at t0 [m/s]: exponentially weighted means of the forward wind v + k·a and of the airflow a.

    Weights exp(−age/window) on the steps of the last ``window_s`` seconds (age from t0), so
    the newest samples count most. ``k`` None uses the record's own wind (its k). Zeros
    without airflow (the drone knows no wind).
    """
    if not rec.has_airflow or rec.steps == 0:
        return np.zeros(2), np.zeros(2)
    age = rec.t[-1] - (rec.t[:-1] + 0.5 * rec.dt)
    sel = age <= max(window_s, rec.dt)
    weight = np.exp(-age[sel] / max(window_s, 1e-9))
    weight /= weight.sum()
    if k is None or k == rec.k:
        wn, we = rec.w_north[sel], rec.w_east[sel]
    else:
        wn, we = rec.v_north[sel] + k * rec.a_north[sel], rec.v_east[sel] + k * rec.a_east[sel]
    w = np.array([np.dot(weight, wn), np.dot(weight, we)])
    a = np.array([np.dot(weight, rec.a_north[sel]), np.dot(weight, rec.a_east[sel])])
    return w, a


def headway(w_hat: np.ndarray, direction: np.ndarray, u: float) -> float:
    """Ground speed [m/s] along the unit ``direction`` at air speed ``u`` [m/s] in the wind ``w_hat``; ≤ 0: none."""
    wpar = float(np.dot(w_hat, direction))
    wperp = float(w_hat[0] * direction[1] - w_hat[1] * direction[0])
    disc = u * u - wperp * wperp
    return wpar + float(np.sqrt(disc)) if disc > 0 else -1.0


def _expected_ground_speed(w_hat: np.ndarray, direction: np.ndarray, cruise: float, u_max: float) -> float:
    """Ground speed [m/s] along ``direction`` at air speed ``cruise`` in ``w_hat`` (u_max when cruise makes
    less than G_MIN_MS), as the kernel's wind-triangle command computes it; ≤ 0: no headway."""
    for u in (cruise, u_max):
        g = headway(w_hat, direction, u)
        if g >= G_MIN_MS:
            return g
    return g


def straight_horizon(t_max: float, h_top: float, sc: Scenario) -> int:
    """Step horizon of a straight-line run [steps]: T_max, then the longest possible final descent.

    ``RequestError`` (field ``dt_s``) past :data:`homewind.core.budget.MAX_RUN_STEPS`."""
    steps = math.ceil(t_max / sc.dt_s) + math.ceil(h_top / sc.descent_rate / sc.dt_s) + 2
    budget.check_steps(steps, f"a return of up to {t_max:.6g} s (t_max_s) at dt_s {sc.dt_s:g} s")
    return steps


def mirror_wind(rec: ForwardRecord, steps: int) -> np.ndarray:
    """The mirrored forward wind w_F,j(k), j = max(N − 1 − k, 0), for return steps 0..steps−1 (steps, 2) [m/s]."""
    j = np.maximum(rec.steps - 1 - np.arange(max(steps, 1)), 0)
    return np.column_stack([rec.w_north[j], rec.w_east[j]])


def make_context(rec: ForwardRecord, sc: Scenario, *, u_max: float, window_s: float = 30.0,
                 k_belief: float | None = None, k_true: float | None = None, fix: tuple[float, float] | None = None,
                 recorded: tuple[np.ndarray, int] | None = None) -> ReturnContext:
    """Build the :class:`ReturnContext` of one instant.

    ``rec`` carries the truth wind (its ``k`` is k_true); ``k_belief`` (default ``rec.k``) is
    the drone's calibration; ``u_max`` [m/s] resolved; ``fix`` the GNSS position at t0
    [m] (default ``rec.true_start``); ``recorded`` = (wind series after t0 (L, 2) [m/s],
    steps of it from data) for ``wind_source = "recorded"``. T_max and the horizon are
    computed here when the scenario leaves them None.
    """
    k_b = rec.k if k_belief is None else float(k_belief)
    k_t = rec.k if k_true is None else float(k_true)
    w_hat, a_hat = frozen_wind(rec, window_s, k=k_b)
    if sc.cruise_rule == "airframe":
        cruise = AIRFRAME_CRUISE_FRACTION * u_max
    else:
        cruise = cruise_speed(rec, u_max)
    believed = np.array(rec.believed, dtype=float)
    t_max = sc.t_max_s
    if t_max is None:
        # DESIGN §5: 3·D/V + 60 s. Under the airframe rule V is an air speed: the drone's own
        # expectation of its ground speed home in the wind it estimates is the fair V (into a
        # headwind it is much lower), never below G_MIN_MS
        d = float(np.hypot(*believed))
        v = cruise
        if sc.cruise_rule == "airframe" and d > 0:
            g = _expected_ground_speed(w_hat, -believed / d, cruise, u_max)
            v = max(g, G_MIN_MS) if g > 0 else cruise
        t_max = min(3.0 * d / v + 60.0, MAX_T_MAX_S)
    h_rescue = float(rec.up.max()) + sc.rescue_margin_m
    steps_straight = straight_horizon(t_max, h_rescue, sc)
    horizon = max(steps_straight, rec.steps)
    recorded_steps = 0
    if sc.wind_source == "recorded" and recorded is not None:
        series, recorded_steps = recorded
        base = np.asarray(series, dtype=float)
    elif sc.wind_source == "mirror":
        base = mirror_wind(rec, horizon)
    elif sc.wind_source == "frozen":
        base = frozen_wind(rec, window_s)[0][None, :]
    else:
        base = np.array([[sc.wind_north, sc.wind_east]], dtype=float)
    return ReturnContext(
        rec=rec, scenario=sc,
        v_f=np.column_stack([rec.v_north, rec.v_east]),
        a_f=np.column_stack([rec.a_north, rec.a_east]),
        w_hat=w_hat, a_hat=a_hat, k=k_b, k_true=k_t, cruise=float(cruise), u_max=float(u_max),
        r_home=sc.r_home_m, dt=rec.dt, believed=believed,
        fix=np.array(rec.true_start if fix is None else fix, dtype=float),
        wind_base=np.ascontiguousarray(base), recorded_steps=int(recorded_steps), t_max=float(t_max),
        h_rescue=h_rescue, steps_straight=int(steps_straight),
    )
