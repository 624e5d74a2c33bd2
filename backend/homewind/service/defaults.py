"""The request defaults and limits every door uses: the CLI's flags, the API's bodies, the exports' queries.

Kept apart from :mod:`homewind.service.rescue` (which imports the whole engine) so that the
CLI can build its parser and print its help without compiling anything.
"""

from homewind.core.method_ids import METHODS

MAX_DRAWS = 2000
# the load option ``airflow`` (service.flights.load_flight): the anemometer where one flew, else the wind from
# the attitude (auto); the wind from the attitude even when an anemometer flew; no airflow at all
AIRFLOW_CHOICES = ("auto", "attitude", "none")
UTC_OFFSET_MAX_H = 14.0  # [h] the load option utc_offset_h: every civil zone is within ±14 h of UTC
MAX_INSTANT_DRAWS = 100_000  # loss sweep: instants × draws (× methods runs): ~10 s of work on one core

# THE defaults table (issue 11): what a request that leaves a key out gets, at every door (CLI flags,
# API bodies, export and report queries, the dashboard's controls). 100 draws: the median and p95 of
# the landing error settle to a few per cent, and all seven methods fly them in ~0.2 s (bench_rescue).
DEFAULTS: dict = {
    "preset": "physical",
    "methods": list(METHODS),
    "loss_time_s": None,  # None = LOSS_TIME_RULE
    "draws": 100,
    "seed": 0,
    "alpha": 0.9,
    "beta": 0.1,
    "sign": "plus",
    "epsilon": 0.0,
    "ratio_clip": None,
    "lasso_lambda": 0.01,
    "lasso_train": "self",
    "wind_window_s": 30.0,
    "overrides": {},
}
LOSS_TIME_RULE = ("loss_time_s null: GNSS is lost at the moment of greatest distance from home (the GNSS track; "
                  "the dead-reckoned track for a log without GNSS)")
# evaluate only: lasso trains on the other flights of the batch (leave-one-flight-out), the reason to batch
EVALUATE_DEFAULTS: dict = {"lasso_train": "library", "loss_sweep": None}
