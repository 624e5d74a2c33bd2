"""The ``airflow`` load option: which airflow a flight carries (service.flights.load_flight).

``auto`` keeps the anemometer where one flew (a merged log or a TriSonica file) and falls back to
the wind from the attitude; ``attitude`` fits the tilt law even when an anemometer flew (the
CMU FT205 against an independent wind, README "CMU leg-to-leg wind shift"); ``none`` drops the
airflow. On real logs: a CMU Matrice 100 flight (anemometer and attitude) and the steady sample.
"""

from __future__ import annotations

import numpy as np
import pytest

from homewind.core.attitude import with_attitude_airflow
from homewind.errors import RequestError
from homewind.service.flights import analyze_summary, load_flight, load_flight_files
from tests.api.conftest import sample_file

CMU_1 = "cmu-m100-energy/flight_1.csv"
CMU_NO_ATTITUDE = "cmu-m100-energy/flight_211.csv"  # its quaternion columns are empty: no attitude


def test_auto_keeps_the_anemometer_and_attitude_replaces_it(realdata):
    auto = load_flight_files(realdata / CMU_1, mapping="cmu-m100")
    att = load_flight_files(realdata / CMU_1, mapping="cmu-m100", airflow="attitude")
    assert auto.has_airflow and not auto.airflow_from_attitude
    assert att.has_airflow and att.airflow_from_attitude
    # the same fit as the attitude path of a log without an anemometer, bit for bit
    bare = auto.without_airflow()
    ref, reason = with_attitude_airflow(bare)
    assert reason is None
    np.testing.assert_array_equal(att.airflow_north, ref.airflow_north)
    np.testing.assert_array_equal(att.airflow_valid, ref.airflow_valid)
    # the two instruments differ: the anemometer reading is not what the attitude gives
    both = auto.airflow_valid & att.airflow_valid
    assert np.nanmax(np.abs(auto.airflow_north[both] - att.airflow_north[both])) > 0.5
    summary = analyze_summary(att)
    assert summary["airflow"]["source"] == "attitude"
    assert summary["airflow"]["corr_north"] < -0.9   # the virtual sensor opposes the motion, as a real one


def test_none_drops_every_airflow(realdata):
    flight = load_flight_files(realdata / CMU_1, mapping="cmu-m100", airflow="none")
    assert flight.airflow_north is None and not flight.has_airflow
    assert analyze_summary(flight)["airflow"] is None
    # a log without an anemometer gets no attitude wind either
    steady = load_flight(sample_file("steady"), "steady.csv", airflow="none")
    assert steady.airflow_north is None


def test_refusals_name_the_airflow_field(realdata):
    with pytest.raises(RequestError) as exc:
        load_flight(sample_file("steady"), "steady.csv", anemometer=sample_file("steady", "anemometer"),
                    anemometer_name="anemometer.txt", airflow="attitude")
    assert exc.value.field == "airflow" and "anemometer log" in str(exc.value)
    with pytest.raises(RequestError) as exc:
        load_flight_files(realdata / CMU_NO_ATTITUDE, mapping="cmu-m100", airflow="attitude")
    assert exc.value.field == "airflow" and "flight_211.csv" in str(exc.value) and "pitch/roll" in str(exc.value)
    with pytest.raises(RequestError) as exc:
        load_flight(sample_file("steady"), "steady.csv", airflow="anemometer")
    assert exc.value.field == "airflow" and "auto, attitude, none" in str(exc.value)
