"""Batch evaluation over flights: per flight, pooled, LASSO leave-one-flight-out."""

from __future__ import annotations

import numpy as np
import pytest

from homewind.core.evaluate import evaluate_flights
from homewind.core.plan import MethodParams, prepare, run_methods
from homewind.errors import RequestError
from tests.core.flights import make_flight


def _flights():
    return [
        ("a", make_flight(wind=(3.0, 1.0), seed=1)),
        ("b", make_flight(wind=(-2.0, 4.0), gust_sigma=1.0, seed=2, waypoints=((300.0, 300.0),))),
        ("c", make_flight(airflow=False, waypoints=((0.0, 400.0),))),
    ]


def test_pooled_figures_are_the_draws_of_every_flight_together():
    flights = _flights()
    out = evaluate_flights(flights, ["replay", "triangle"], MethodParams(), preset="physical", overrides=None,
                           draws=4, seed=3,
                           summary=lambda r: {"method": r.method, "errors": r.metrics.error_m.tolist()})
    assert [f["flight"] for f in out["flights"]] == ["a", "b", "c"]
    for i, method in enumerate(["replay", "triangle"]):
        pooled = out["pooled"][i]
        errors = np.concatenate([f["results"][i]["errors"] for f in out["flights"]])
        assert pooled["method"] == method and pooled["flights"] == 3
        assert pooled["landing_error_m"]["median"] == np.median(errors)
        assert pooled["success_rate"]["20m"] == np.mean(errors <= 20.0)
    # a flight evaluated alone gives the same numbers as inside the batch (same seed)
    alone = run_methods(prepare(flights[1][1], "physical"), ["triangle"], MethodParams(), draws=4, seed=3)[0]
    assert out["flights"][1]["results"][1]["errors"] == alone.metrics.error_m.tolist()


def test_lasso_library_is_leave_one_flight_out():
    flights = _flights()
    seen = []

    def summary(run):
        seen.append(run.policy.model.samples if run.policy.model else None)
        return {"method": run.method}

    out = evaluate_flights(flights, ["lasso"], MethodParams(lasso_train="library"), preset="paper",
                           overrides=None, draws=1, seed=0, summary=summary)
    a, b, _ = (f.samples for _, f in flights)
    # a trains on b (c has no airflow), b on a, c on a and b
    assert seen == [b, a, a + b]
    assert out["pooled"][0]["leave_one_flight_out"] is True and out["pooled"][0]["flights"] == 3


def test_a_flight_that_cannot_be_rescued_is_skipped_and_left_out():
    """A loss time past the end of one flight skips that flight only (entry with an error, no results)."""
    long_one = ("long", make_flight(waypoints=((600.0, 0.0), (600.0, 400.0)), seed=1, wind=(2.0, 0.0)))
    short_one = ("short", make_flight(waypoints=((100.0, 0.0),), seed=2, wind=(2.0, 0.0)))
    t_loss = 0.5 * float(long_one[1].t[-1])
    assert t_loss > short_one[1].t[-1]  # beyond the short flight's log
    out = evaluate_flights([short_one, long_one], ["replay", "lasso"], MethodParams(lasso_train="library"),
                           preset="paper", overrides=None, draws=2, seed=0, loss_time_s=t_loss)
    skipped, done = out["flights"]
    assert skipped["flight"] == "short" and skipped["results"] == []
    assert skipped["error"]["code"] == "invalid_request" and "loss_time_s" in skipped["error"]["message"]
    assert done["flight"] == "long" and "error" not in done and len(done["results"]) == 2
    assert [p["flights"] for p in out["pooled"]] == [1, 0]  # lasso: the skipped flight is no training data
    alone = evaluate_flights([long_one], ["replay"], MethodParams(), preset="paper", overrides=None, draws=2,
                             seed=0, loss_time_s=t_loss)
    assert out["pooled"][0]["landing_error_m"] == alone["pooled"][0]["landing_error_m"]


def test_no_flight_can_be_evaluated_is_an_error_naming_each():
    flights = [("first", make_flight(waypoints=((100.0, 0.0),))), ("second", make_flight(waypoints=((0.0, 80.0),)))]
    with pytest.raises(RequestError) as info:
        evaluate_flights(flights, ["replay"], MethodParams(), preset="paper", overrides=None, draws=1, seed=0,
                         loss_time_s=10_000.0)
    assert "first:" in str(info.value) and "second:" in str(info.value)
    assert info.value.field == "loss_time_s"


# the estimate takes a straight-line method's horizon at the farthest point, the longest return: an upper
# estimate, within this factor on these flights (every moment of a sweep is far from home); measured 1.05 on the
# 40 CMU flights × 60 moments
WORK_ESTIMATE_TOL = 1.25


def _fleet():
    return [(f"f{i}", make_flight(waypoints=((300.0 + 50 * i, 0.0), (300.0, 200.0)), seed=i, wind=(2.0, -1.0)))
            for i in range(3)]


@pytest.mark.parametrize("loss_sweep", [None, 6])
def test_the_work_estimate_is_what_the_evaluation_charges(loss_sweep):
    """The work estimate screen_flight makes before anything flies against the element-steps the simulator
    charges as it flies: within WORK_ESTIMATE_TOL, so the ceiling refuses what it would have refused later."""
    from homewind.core import budget
    from homewind.core.evaluate import PREP_ELEMENT_STEPS, Settings, screen_flight

    methods = ("replay", "wpm", "triangle", "flow", "bearing")
    s = Settings(methods, MethodParams(), "physical", None, 8, 0, None, loss_sweep)
    estimate = sum(screen_flight(f, s)[2] for _, f in _fleet())
    with budget.limits(None, 10**15):
        evaluate_flights(_fleet(), methods, MethodParams(), preset="physical", overrides=None, draws=8, seed=0,
                         loss_sweep=loss_sweep)
        charged = budget._local.budget["used"]
    simulated = estimate - 3 * (loss_sweep or 1) * PREP_ELEMENT_STEPS
    assert charged <= simulated <= WORK_ESTIMATE_TOL * charged


def test_a_batch_over_the_ceiling_is_refused_whole_before_any_flight_flies():
    """Not 200 for the flights that fit before the ceiling and errors for the rest (the REST trial's bug): a
    WorkLimit for the request, before the first flight is flown."""
    from homewind.core import budget
    from homewind.core.evaluate import EVALUATE_TOO_BIG, Settings, evaluate_settings, screen_flight

    s = Settings(("replay", "triangle"), MethodParams(), "physical", None, 4, 0, None, 5)
    flights = _fleet()
    one = screen_flight(flights[0][1], s)[2]
    flown = []
    with budget.limits(None, 2 * one), pytest.raises(budget.WorkLimit) as exc:   # room for about two of three
        evaluate_settings(flights, s, flown=lambda: flown.append(1))
    assert flown == [] and exc.value.field == "draws"
    assert "HOMEWIND_MAX_WORK" in str(exc.value) and EVALUATE_TOO_BIG in str(exc.value)
