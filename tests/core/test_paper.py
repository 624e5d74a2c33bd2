"""The paper's evaluation reproduced under preset ``paper``, and the ``physical`` preset's verdict.

Under ``paper`` (κ 0, truth reconstructed, replayed readings at the mirrored point,
γ = 1): ``replay`` and ``wpm`` with α + β = 1 land at 0 m, on synthetic flights and on
every real log in ../shared/realdata that parses; with γ ≠ 1 the error grows with β and
with γ; the chronological reading order gives non-zero errors at γ = 1.
"""

from __future__ import annotations

import numpy as np
import pytest

from homewind.core.plan import MethodParams, prepare, run_methods
from homewind.core.sweep import sweep_wpm
from homewind.errors import RequestError
from homewind.ingest import read_flight_log
from homewind.synth.mission import simulate_mission
from tests.core.flights import make_flight

# A replay sums N ≈ 10^3..10^4 step displacements of < 10 m in float64: the landing point
# is exact up to ~N·ulp(10^3 m) ≈ 1e-9 m. 1e-6 m leaves three orders of margin.
ROUNDING_M = 1e-6
ALPHA_BETA_ON_THE_LINE = [(1.0, 0.0), (0.9, 0.1), (0.5, 0.5), (0.0, 1.0)]

REAL_LOGS = [
    ("airdata-robbrennan/mini-2-Sep-5th-2021-07-23PM-Flight-Airdata.csv", None),
    ("dji-txtlog2csv-p4p/test_drone_log.csv", None),
    ("nmt-m600p-trisonica/20230419-Flight0_merge.csv", "nmt-m600p"),
    ("cmu-m100-energy/flight_1.csv", "cmu-m100"),
    ("cmu-m100-energy/flight_100.csv", "cmu-m100"),
]


def _wpm_and_replay_errors(flight, overrides=None):
    prep = prepare(flight, "paper", overrides)
    out = {}
    for alpha, beta in ALPHA_BETA_ON_THE_LINE:
        run = run_methods(prep, ["wpm"], MethodParams(alpha=alpha, beta=beta), draws=2, seed=0)[0]
        out[(alpha, beta)] = run.metrics.error_m
    out["replay"] = run_methods(prep, ["replay"], MethodParams(), draws=2, seed=0)[0].metrics.error_m
    return prep, out


@pytest.mark.parametrize("kind", ["calm", "gusty-wind", "rate-10hz"])
def test_paper_gamma_one_lands_at_zero_on_synthetic_flights(kind):
    flight = {
        "calm": make_flight(),
        "gusty-wind": make_flight(wind=(4.0, -3.0), gust_sigma=1.5, seed=5, k=0.75),
        "rate-10hz": make_flight(wind=(2.0, 2.0), rate_hz=10.0, speed=6.0),
    }[kind]
    _, errors = _wpm_and_replay_errors(flight)
    for key, err in errors.items():
        assert np.all(err < ROUNDING_M), (key, err)


@pytest.mark.parametrize("path,mapping", REAL_LOGS, ids=[p.split("/")[0] + "/" + p.split("/")[-1][:12]
                                                        for p, _ in REAL_LOGS])
def test_paper_gamma_one_lands_at_zero_on_real_logs(realdata, path, mapping):
    flight = read_flight_log(realdata / path, mapping=mapping)
    prep, errors = _wpm_and_replay_errors(flight)
    assert prep.rec.steps > 100  # a real forward phase, not a degenerate one
    for key, err in errors.items():
        assert np.all(err < ROUNDING_M), (key, err)


def test_real_excerpt_without_forward_phase_is_a_clear_request_error(realdata):
    flight = read_flight_log(realdata / "flightreader-m300-excerpt/DJIFlightRecord_2023-11-01_14-04-35.head_excerpt.csv")
    with pytest.raises(RequestError) as exc:
        prepare(flight, "paper")
    # its two rows never leave the takeoff point: said so, not blamed on a loss time nobody gave
    assert exc.value.field is None and "never more than" in str(exc.value)


def test_paper_error_grows_with_beta_and_with_gamma():
    flight = make_flight(wind=(4.0, -3.0), gust_sigma=1.0, seed=2, k=0.75)
    betas = np.array([0.0, 0.05, 0.1, 0.15, 0.3])
    medians = []
    for lo, hi in ((1.0, 1.5), (2.0, 3.0), (3.0, 5.0)):  # the paper's γ ranges [2, 3] and [3, 5]
        prep = prepare(flight, "paper", {"gamma_lo": lo, "gamma_hi": hi})
        out = sweep_wpm(prep, MethodParams(), 1.0 - betas, np.array([0.0]), draws=5, seed=3)
        err = np.array(out["line"]["median_error_m"])  # line α + β = 1, α = 1 − β
        assert err[0] < ROUNDING_M  # β = 0 is a pure replay whatever γ
        assert np.all(np.diff(err) > 0), err
        medians.append(err)
    assert np.all(np.diff(np.array(medians)[:, 1:], axis=0) > 0)


def test_chronological_reading_order_gives_nonzero_error_at_gamma_one():
    flight = make_flight(wind=(4.0, -3.0), gust_sigma=1.5, seed=5, k=0.75)
    _, mirror = _wpm_and_replay_errors(flight)
    _, chrono = _wpm_and_replay_errors(flight, {"reading_order": "chronological"})
    assert np.all(chrono["replay"] < ROUNDING_M)  # replay reads no airflow
    assert np.all(chrono[(0.9, 0.1)] > 1.0)  # [m] the forward log read in its own order
    assert np.all(mirror[(0.9, 0.1)] < ROUNDING_M)


@pytest.mark.parametrize("preset,seed", [("steady", 2), ("gusty", 3)])
def test_physical_triangle_beats_replay_and_wpm_by_three_times(preset, seed):
    """Synthetic Airdata-like flights of homewind.synth: steady 5 m/s and gusty 8 m/s wind."""
    flight = simulate_mission(preset, seed).flight
    prep = prepare(flight, "physical")
    runs = {r.method: r for r in run_methods(prep, ["replay", "wpm", "triangle"], MethodParams(), draws=30, seed=7)}
    med = {m: float(np.median(r.metrics.error_m)) for m, r in runs.items()}
    assert med["replay"] >= 3 * med["triangle"], med
    assert med["wpm"] >= 3 * med["triangle"], med


def test_physical_on_the_real_m600_flight(realdata):
    """The merged DJI M600 Pro + TriSonica flight (5-7 m/s wind, mostly hovering)."""
    flight = read_flight_log(realdata / "nmt-m600p-trisonica/20230419-Flight0_merge.csv", mapping="nmt-m600p")
    prep = prepare(flight, "physical")
    assert prep.rec.has_airflow and prep.rec.truth == "gnss"
    assert 0.3 <= prep.rec.k <= 2.0  # DESIGN §3.3 range; real data gives 0.7-0.8
    runs = {r.method: r for r in run_methods(prep, ["replay", "triangle"], MethodParams(), draws=20, seed=0)}
    med = {m: float(np.median(r.metrics.error_m)) for m, r in runs.items()}
    # replay drifts with the wind for the whole forward time (~1167 s): kilometres
    assert med["replay"] > 1000.0
    assert med["triangle"] * 3 <= med["replay"], med
