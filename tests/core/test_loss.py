"""GNSS loss and the forward phase on the return step (DESIGN §4)."""

from __future__ import annotations

import numpy as np
import pytest

from homewind.core.forward import dead_reckon_from_origin
from homewind.core.loss import default_loss_time, forward_record
from homewind.errors import RequestError
from homewind.flight import Flight
from tests.core.flights import make_flight

EXACT_M = 1e-9  # float64 sums of a few thousand metre-sized terms: 1e-9 m is ~1e4 ulp


def _irregular_flight(seed: int = 3) -> Flight:
    """Jittered 7..13 Hz samples with a 30 s gap, random velocities and airflow."""
    rng = np.random.default_rng(seed)
    dt = rng.uniform(0.07, 0.13, 1500)
    dt[700] = 30.0  # a logging gap
    t = np.concatenate(([0.0], np.cumsum(dt)))
    n = t.size
    vn, ve = rng.normal(3, 2, n), rng.normal(-1, 2, n)
    north = np.concatenate(([0.0], np.cumsum(vn[:-1] * np.diff(t))))
    valid = np.ones(n, bool)
    an = rng.normal(0, 1, n)
    an[100:110] = np.nan
    return Flight(t=t, v_north=vn, v_east=ve, v_up=np.zeros(n), height=np.full(n, 20.0), yaw=np.zeros(n),
                  lat=48.2 + north / 111e3, lon=np.full(n, 1.6), gnss_valid=valid,
                  airflow_north=an, airflow_east=rng.normal(0, 1, n))


def test_resampled_steps_sum_to_the_dead_reckoned_position_exactly():
    flight = _irregular_flight()
    rec = forward_record(flight, loss_time_s=150.0, dt_s=0.2)
    dr_n, dr_e = dead_reckon_from_origin(flight)
    assert abs(rec.time_s - 150.0) <= 0.1 + 1e-12  # snapped to the grid, at most dt/2 away
    assert abs(np.sum(rec.v_north) * rec.dt - np.interp(rec.time_s, flight.t, dr_n)) < EXACT_M
    assert abs(np.sum(rec.v_east) * rec.dt - rec.believed[1]) < EXACT_M
    assert rec.steps == round(rec.time_s / 0.2)
    assert np.all(np.isfinite(rec.a_north))  # invalid airflow samples were filled


def test_default_loss_time_is_the_greatest_distance_from_home():
    flight = make_flight(waypoints=((300.0, 0.0), (300.0, 300.0), (0.0, 300.0)), speed=5.0)
    t0 = default_loss_time(flight)
    rec = forward_record(flight)
    assert abs(rec.time_s - t0) <= 0.1 + 1e-12
    assert abs(rec.distance_m - np.hypot(300.0, 300.0)) < 0.5  # the far corner, within one step


def test_truth_gnss_takes_the_gnss_start_and_falls_back_without_gnss():
    flight = make_flight(gnss_offset=(5.0, 0.0))
    rec = forward_record(flight, truth="gnss")
    assert rec.truth == "gnss"
    assert 3.0 < rec.forward_drift_m < 5.0  # the drift grows linearly to 5 m at the log's end
    bare = make_flight(gnss=False)
    rec = forward_record(bare, truth="gnss")
    assert rec.truth == "reconstructed" and rec.forward_drift_m == 0.0


def test_forward_wind_is_v_plus_k_a():
    flight = make_flight(wind=(3.0, -2.0), k=0.75)
    rec = forward_record(flight, k=0.75)
    assert np.allclose(rec.w_north, 3.0, atol=EXACT_M) and np.allclose(rec.w_east, -2.0, atol=EXACT_M)


@pytest.mark.parametrize("t0", [-5.0, 0.05, 1e6, float("nan")])
def test_bad_loss_time_is_a_request_error(t0):
    with pytest.raises(RequestError) as exc:
        forward_record(make_flight(), loss_time_s=t0)
    assert exc.value.field == "loss_time_s"


def test_a_log_that_never_leaves_home_says_so_not_a_loss_time():
    """The default loss moment of a drone that stays put is its takeoff: the refusal names that, not the
    loss_time_s the user never gave (the new-user trial on CMU flight 211)."""
    flight = make_flight()
    still = flight.replace(v_north=np.zeros(flight.samples), v_east=np.zeros(flight.samples),
                           lat=np.full(flight.samples, 48.2), lon=np.full(flight.samples, 1.6))
    with pytest.raises(RequestError) as exc:
        forward_record(still, loss_time_s=default_loss_time(still), by_default=True)
    assert exc.value.field is None and "never more than 0.0 m from its takeoff point" in str(exc.value)
    with pytest.raises(RequestError) as exc:   # the same moment given by the user: their loss time is named
        forward_record(still, loss_time_s=default_loss_time(still))
    assert exc.value.field == "loss_time_s"
