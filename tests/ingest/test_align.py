"""attach_airflow: absolute-clock placement, cross-correlation refinement, resampling.

A synthetic manoeuvring flight in a known wind is built directly as a Flight; its
airflow a = w - v is written as TriSonica lines by a logger whose clock is 3.4 s behind,
parsed, attached, and compared with the truth. The same is done on the real M600 Pro
flight (its measured airflow written back as TriSonica lines with a known shift).
"""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import numpy as np
import pandas as pd
import pytest

from homewind.core.airflow import north_east_to_body
from homewind.errors import RequestError
from homewind.flight import Flight
from homewind.ingest.align import MAX_INTERP_GAP_S, WEAK_SCORE, attach_airflow
from homewind.ingest.trisonica import parse_trisonica

START = datetime(2026, 6, 1, 10, 0, 0, tzinfo=UTC)
FLIGHT_HZ = 10.0
ANEMO_HZ = 5.0
ONE_ANEMO_SAMPLE_S = 1.0 / ANEMO_HZ  # "lag recovered within one sample"
CLOCK_BEHIND_S = 3.4  # the logger's clock runs this much behind the drone's
WIND = (4.0, -3.0)  # [m/s] north, east
# Linear interpolation of the 5 Hz record (curvature ~1 m/s^3 -> h^2/8 ~ 0.005 m/s), values
# printed to 0.01 m/s, and a lag error of a few ms at ~2 m/s^2: 0.05 m/s bounds them all.
AIRFLOW_TOL_MS = 0.05
# In a steady wind -a = v - w is v plus a constant, so the score (normalised correlation of
# -a with v) misses 1 only by the AIRFLOW_TOL_MS-sized errors above against a ground-velocity
# spread of ~4 m/s: 1 - score <~ (0.05/4)^2 / 2 < 1e-4. 0.99 is that bound with a wide margin.
SYNTH_MIN_SCORE = 0.99
FLIGHT_S = 300.0  # [s] length of the synthetic flight
ANEMO_FIRST_S, ANEMO_LAST_S = 5.0, 295.0  # [s] the anemometer records only this part of it
# No extrapolation: only samples inside the log's span get airflow; its 0.07 s offset off the
# flight's grid and the half-open arange lose at most one anemometer step of that span.
COVERED_FRACTION = (ANEMO_LAST_S - ANEMO_FIRST_S - 2 * ONE_ANEMO_SAMPLE_S) / FLIGHT_S


def truth(t):
    """Ground velocity [m/s] and yaw [deg] of a manoeuvring drone; yaw crosses 0/360."""
    vn = 6.0 * np.sin(2 * np.pi * t / 40.0) + 2.0 * np.sin(2 * np.pi * t / 13.0)
    ve = 5.0 * np.cos(2 * np.pi * t / 55.0) + 1.5 * np.sin(2 * np.pi * t / 9.0)
    yaw = (20.0 + 120.0 * np.sin(2 * np.pi * t / 70.0)) % 360.0
    return vn, ve, yaw


def make_flight(duration_s=FLIGHT_S, start_utc=START):
    t = np.arange(0.0, duration_s, 1.0 / FLIGHT_HZ)
    vn, ve, yaw = truth(t)
    n = t.size
    return Flight(t=t, v_north=vn, v_east=ve, v_up=np.zeros(n), height=np.full(n, 20.0), yaw=yaw,
                  lat=np.full(n, np.nan), lon=np.full(n, np.nan), gnss_valid=np.zeros(n, bool),
                  start_utc=start_utc, dialect="synthetic", source="synthetic")


def airflow_truth(t):
    vn, ve, _ = truth(t)
    return WIND[0] - vn, WIND[1] - ve


def trisonica_lines(t_true, *, clock="iso", bad=()):
    """TriSonica lines for the true times ``t_true`` [s after START]; indices in ``bad`` get sentinels."""
    an, ae = airflow_truth(t_true)
    right, fwd = north_east_to_body(an, ae, truth(t_true)[2])
    out = []
    for k, (tk, u, v) in enumerate(zip(t_true, right, fwd, strict=True)):
        stamp = START + timedelta(seconds=float(tk) - CLOCK_BEHIND_S)
        if k in bad:
            u = v = -99.99
        rec = f"S  {np.hypot(u, v):05.2f} D  000 U {u: 06.2f} V {v: 06.2f} W  00.05 T  21.50"
        if clock == "iso":
            out.append(f"{stamp.strftime('%Y-%m-%dT%H:%M:%S.%f')}Z {rec}")
        elif clock == "epoch":
            out.append(f"{stamp.timestamp():.3f} {rec}")
        else:
            out.append(rec)
    return ("\n".join(out) + "\n").encode()


def anemo_times(first=ANEMO_FIRST_S, last=ANEMO_LAST_S):
    return np.arange(first, last, 1.0 / ANEMO_HZ) + 0.07  # not on the flight's grid


def test_time_alignment_recovers_the_clock_offset_and_the_airflow():
    flight = make_flight()
    log = parse_trisonica(trisonica_lines(anemo_times()), "tsm.txt")
    out = attach_airflow(flight, log)
    meta = out.airflow_meta
    assert meta.aligned_by == "time"
    assert meta.lag_s == pytest.approx(CLOCK_BEHIND_S, abs=ONE_ANEMO_SAMPLE_S)
    assert meta.lag_score > SYNTH_MIN_SCORE
    an, ae = airflow_truth(flight.t)
    ok = out.airflow_valid
    assert np.count_nonzero(ok) > COVERED_FRACTION * flight.samples
    assert np.max(np.abs(out.airflow_north[ok] - an[ok])) < AIRFLOW_TOL_MS
    assert np.max(np.abs(out.airflow_east[ok] - ae[ok])) < AIRFLOW_TOL_MS
    # wind = v + a recovers the known wind everywhere
    assert np.max(np.abs(out.v_north[ok] + out.airflow_north[ok] - WIND[0])) < AIRFLOW_TOL_MS


def test_user_clock_offset_is_applied_before_the_search():
    flight = make_flight()
    log = parse_trisonica(trisonica_lines(anemo_times(), clock="epoch"), "tsm.txt")
    out = attach_airflow(flight, log, clock_offset_s=CLOCK_BEHIND_S, max_lag_s=2.0)
    assert out.airflow_meta.lag_s == pytest.approx(0.0, abs=ONE_ANEMO_SAMPLE_S)
    assert out.airflow_meta.clock_offset_s == CLOCK_BEHIND_S


def test_no_extrapolation_outside_the_anemometer_span():
    flight = make_flight()
    log = parse_trisonica(trisonica_lines(anemo_times(first=50.0, last=120.0)), "short.txt")
    out = attach_airflow(flight, log)
    t_on_flight = log.t_utc - START.timestamp() + out.airflow_meta.lag_s
    inside = (flight.t >= t_on_flight[0]) & (flight.t <= t_on_flight[-1])
    assert not out.airflow_valid[~inside].any()
    assert np.isnan(out.airflow_north[~inside]).all()
    assert out.airflow_valid[inside].all()
    assert any("covers only" in w for w in out.warnings)  # 70 s of a 300 s flight


def test_invalid_samples_do_not_leak_and_long_outages_stay_empty():
    flight = make_flight()
    t_true = anemo_times()
    single = {200, 400}  # isolated sentinel records: bridged by their valid neighbours
    outage = set(range(600, 620))  # 4 s of sentinels: longer than MAX_INTERP_GAP_S
    log = parse_trisonica(trisonica_lines(t_true, bad=single | outage), "bad.txt")
    assert log.samples_invalid == len(single | outage)
    out = attach_airflow(flight, log)
    an, _ = airflow_truth(flight.t)
    ok = out.airflow_valid
    assert np.max(np.abs(out.airflow_north[ok] - an[ok])) < AIRFLOW_TOL_MS  # no -99.99 leaked
    t_on_flight = t_true - CLOCK_BEHIND_S + out.airflow_meta.lag_s
    gap_lo, gap_hi = t_on_flight[599], t_on_flight[620]
    assert gap_hi - gap_lo > MAX_INTERP_GAP_S
    in_gap = (flight.t > gap_lo) & (flight.t < gap_hi)
    assert in_gap.any() and not ok[in_gap].any()
    for k in single:
        near = np.abs(flight.t - t_on_flight[k]) < ONE_ANEMO_SAMPLE_S
        assert ok[near].all()


def test_without_absolute_clock_aligns_by_cross_correlation():
    flight = make_flight(start_utc=None)
    t_true = anemo_times(first=40.0, last=260.0)
    log = parse_trisonica(trisonica_lines(t_true, clock="bare"), "bare.txt", rate_hz=ANEMO_HZ)
    out = attach_airflow(flight, log)
    meta = out.airflow_meta
    assert meta.aligned_by == "xcorr"
    # the first bare record is at t_rel 0; it was taken at t_true[0] on the flight clock
    assert meta.lag_s == pytest.approx(t_true[0], abs=ONE_ANEMO_SAMPLE_S)
    assert any("cross-correlation alone" in w for w in out.warnings)
    an, _ = airflow_truth(flight.t)
    ok = out.airflow_valid
    assert np.max(np.abs(out.airflow_north[ok] - an[ok])) < AIRFLOW_TOL_MS


def test_hovering_drone_keeps_the_clock_placement_and_says_so():
    flight = make_flight()
    still = flight.replace(v_north=np.zeros(flight.samples), v_east=np.zeros(flight.samples))
    log = parse_trisonica(trisonica_lines(anemo_times(), clock="epoch"), "tsm.txt")
    out = attach_airflow(still, log)
    assert out.airflow_meta.lag_s == 0.0
    assert any("barely moves" in w for w in out.warnings)


@pytest.mark.parametrize("n", [1, 2, 5, 19])
@pytest.mark.parametrize("clock", ["iso", "epoch"])
def test_a_log_of_a_few_samples_is_refused_naming_the_count(n, clock):
    """A handful of lines (the manual's two example lines, a cut file) is a clear refusal, never a crash."""
    flight = make_flight()
    log = parse_trisonica(trisonica_lines(anemo_times()[:n], clock=clock), "tsm.txt")
    with pytest.raises(RequestError) as exc:
        attach_airflow(flight, log)
    assert exc.value.field == "anemometer"
    assert f"{n} valid anemometer sample(s)" in str(exc.value) and "tsm.txt" in str(exc.value)


def test_a_log_too_short_to_align_says_so_not_that_it_misses_the_flight():
    flight = make_flight()
    log = parse_trisonica(trisonica_lines(anemo_times()[:30]), "tsm.txt")   # 30 samples: about 3 s
    with pytest.raises(RequestError, match="overlaps the flight on only") as exc:
        attach_airflow(flight, log)
    assert exc.value.field == "anemometer"


def test_log_far_from_the_flight_is_a_request_error():
    flight = make_flight()
    log = parse_trisonica(trisonica_lines(anemo_times()), "tsm.txt")
    with pytest.raises(RequestError, match="does not overlap") as exc:
        attach_airflow(flight, log, clock_offset_s=3600.0)
    assert "the flight runs 20" in str(exc.value) and "UTC, the anemometer log 20" in str(exc.value)


# --- real data: the M600 Pro merge file --------------------------------------------------------
M600_SHIFT_S = 2.6  # our fake logger's clock is this much behind the merge file's time
# [s] bound on the merge file's own airflow/velocity phase offset (the peak sits about half a
# second off, see the test's docstring)
M600_OWN_PHASE_S = 1.0


def test_real_m600_airflow_written_as_trisonica_is_realigned(realdata):
    """Its own airflow, written back with a shifted clock, is found shifted by exactly that.

    The merged file's airflow and velocity are not perfectly in phase (the
    cross-correlation peaks about half a second off), so the test compares the lag found
    with the shift against the lag found without it.
    """
    df = pd.read_csv(realdata / "nmt-m600p-trisonica" / "20230419-Flight0_merge.csv",
                     usecols=["Seconds", "Um", "Vm", "Vx", "Vy", "Vz", "Yaw"])
    t = df.Seconds.to_numpy()
    n = t.size
    flight = Flight(t=t, v_north=df.Vx.to_numpy(), v_east=df.Vy.to_numpy(), v_up=df.Vz.to_numpy(),
                    height=np.zeros(n), yaw=df.Yaw.to_numpy() % 360.0, lat=np.full(n, np.nan),
                    lon=np.full(n, np.nan), gnss_valid=np.zeros(n, bool), start_utc=START, source="m600")

    def attach(shift_s):
        lines = [f"{START.timestamp() + tk - shift_s:.3f} U {u: 06.2f} V {v: 06.2f}"
                 for tk, u, v in zip(t, df.Um, df.Vm, strict=True)]
        return attach_airflow(flight, parse_trisonica(("\n".join(lines) + "\n").encode(), "m600_tsm.txt"))

    own, shifted = attach(0.0), attach(M600_SHIFT_S)
    median_dt = float(np.median(np.diff(t)))
    assert abs(own.airflow_meta.lag_s) < M600_OWN_PHASE_S  # the file's own phase offset is small
    assert shifted.airflow_meta.lag_s - own.airflow_meta.lag_s == pytest.approx(M600_SHIFT_S, abs=median_dt)
    # not a weak alignment by the aligner's own threshold (it would warn below it)
    assert shifted.airflow_meta.lag_score > WEAK_SCORE
    ok = shifted.airflow_valid
    # the lines are the flight's own samples (no gap, no invalid row): once realigned only the
    # residual own phase offset, at one end of the flight, can lack airflow
    lost = t[~ok]
    assert np.all((lost < t[0] + M600_OWN_PHASE_S) | (lost > t[-1] - M600_OWN_PHASE_S))
    # -a follows v: the sign check of DESIGN §3.3 on the attached series
    assert np.corrcoef(shifted.airflow_north[ok], flight.v_north[ok])[0, 1] < -0.3


def test_flight_without_yaw_is_a_request_error():
    flight = make_flight()
    no_yaw = flight.replace(yaw=np.full(flight.samples, np.nan))
    log = parse_trisonica(trisonica_lines(anemo_times()), "tsm.txt")
    with pytest.raises(RequestError, match="no yaw"):
        attach_airflow(no_yaw, log)
