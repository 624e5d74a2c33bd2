"""Merged research CSVs read through a column mapping, with the two shipped presets."""

from __future__ import annotations

import json
from datetime import UTC, datetime

import numpy as np
import pytest

from homewind.core.forward import dead_reckon, dead_reckon_from_origin, gnss_track
from homewind.errors import ParseError, RequestError
from homewind.ingest import parse_flight_log, read_flight_log

M600 = "nmt-m600p-trisonica/20230419-Flight0_merge.csv"
# DR drift limits [m] measured on these files with the preset's conventions (task brief: "the
# dead-reckoned track must follow the GNSS track"); the wrong conventions give > 100 m.
CMU_DRIFT_MAX_M = {"flight_1.csv": 4.0, "flight_100.csv": 5.0}
M600_DRIFT_MAX_M = 35.0  # 27 m over a 24-min, 1.5 km (GNSS-noise inflated) hover-heavy flight
WRONG_AXES_MIN_M = 100.0  # swapped / sign-flipped axes drift at least this much
# integrated CMU climb vs the altitude [m]: 2.1 m with the 3D quaternion rotation
CMU_CLIMB_TOL_M = 3.0
# corr(v, a) per axis on moving CMU samples must be at most this. Source: the preset's reading
# measured on the 42 real flights (ingest/mapped.py docstring): -0.84 ... -0.99 on flights
# 1 / 100 / 201, while the body-frame reading gives -0.1 ... -0.55 overall and "towards" flips
# the sign; -0.8 keeps a margin above the weakest axis (flight 100 north, -0.84).
CMU_AIRFLOW_CORR_MAX = -0.8
MOVING_MS = 2.0  # "moving" as in checks.MOVING_SPEED_MS and SOURCES.md: |v| > 2 m/s


def max_drift(f, v_north=None, v_east=None):
    gn, ge = gnss_track(f)
    if v_north is None:
        north, east = dead_reckon_from_origin(f)
    else:
        north, east = dead_reckon(f.t, v_north, v_east)
    return float(np.nanmax(np.hypot(north - gn, east - ge)))


def test_m600_preset(realdata):
    f = read_flight_log(realdata / M600, "nmt-m600p")
    assert f.dialect == "mapped" and f.samples == 7303
    assert f.duration_s == pytest.approx(1460.394371)
    assert f.rate_hz == pytest.approx(5.0, rel=1e-3)
    assert f.height[0] == 0.0  # Alt above sea level -> above the first sample
    # naive local 07:10:05.669701 at UTC-7
    assert f.start_utc == datetime(2023, 4, 19, 14, 10, 5, 669701, tzinfo=UTC)
    assert f.has_airflow and f.airflow_meta.aligned_by == "merged"
    assert f.airflow_meta.samples_valid == 7303
    assert max_drift(f) <= M600_DRIFT_MAX_M
    assert max_drift(f, f.v_east, f.v_north) >= WRONG_AXES_MIN_M
    # SOURCES.md: while moving (> 2 m/s) corr(v_north, northR) ~ -0.91 and wind ~ (6.9, 1.1) m/s
    moving = np.hypot(f.v_north, f.v_east) > 2.0
    corr = np.corrcoef(f.v_north[moving], f.airflow_north[moving])[0, 1]
    assert corr == pytest.approx(-0.91, abs=0.03)
    assert np.mean(f.v_north[moving] + f.airflow_north[moving]) == pytest.approx(6.9, abs=0.2)
    assert np.mean(f.v_east[moving] + f.airflow_east[moving]) == pytest.approx(1.1, abs=0.2)


@pytest.mark.parametrize("name", sorted(CMU_DRIFT_MAX_M))
def test_cmu_preset_follows_gnss(realdata, name):
    f = read_flight_log(realdata / "cmu-m100-energy" / name, "cmu-m100")
    assert f.dialect == "mapped" and f.has_gnss and f.has_airflow  # FT205 speed + angle (earth frame)
    assert f.start_utc is None
    assert max_drift(f) <= CMU_DRIFT_MAX_M[name]
    climb = np.concatenate(([0.0], np.cumsum(f.v_up[:-1] * np.diff(f.t))))
    assert np.max(np.abs(climb - f.height)) <= CMU_CLIMB_TOL_M
    steps = np.diff(f.t)
    assert steps.min() < 0.1 < 0.2 < steps.max()  # ~6.7 Hz, irregular: kept as logged, not resampled
    # position_x is the longitude: Pittsburgh is at about -79.8 deg
    assert np.nanmean(f.lon) == pytest.approx(-79.78, abs=0.05)
    assert np.nanmean(f.lat) == pytest.approx(40.46, abs=0.05)


def test_cmu_rows(realdata):
    # README_dataset.txt: flight 1 has 1339 rows, flight 100 has 1042
    assert read_flight_log(realdata / "cmu-m100-energy/flight_1.csv", "cmu-m100").samples == 1339
    assert read_flight_log(realdata / "cmu-m100-energy/flight_100.csv", "cmu-m100").samples == 1042


def test_small_merged_fixture_rotation_by_yaw(test_data):
    f = read_flight_log(test_data / "dji" / "merged_m600p_layout.csv", "nmt-m600p")
    # Um = 1 (right), Vm = -2 (forward): yaw 0 -> (north, east) = (-2, 1); 90 -> (-1, -2); 180 -> (2, -1)
    np.testing.assert_allclose(f.airflow_north, [-2.0, -1.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(f.airflow_east, [1.0, -2.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(f.height, [0.0, 0.1, 0.2], atol=1e-9)
    assert f.start_utc == datetime(2023, 4, 19, 14, 10, 5, 500000, tzinfo=UTC)


def test_json_mapping_and_units(test_data):
    data = (test_data / "dji" / "merged_m600p_layout.csv").read_bytes()
    mapping = json.dumps({"time": "Seconds", "time_unit": "ms", "v_north": "Vx", "v_east": "Vy",
                          "v_down": "Vz", "speed_unit": "km/h", "height": "Alt", "height_kind": "altitude",
                          "height_unit": "ft", "yaw": "Yaw"})
    f = parse_flight_log(data, "m.csv", mapping)
    np.testing.assert_allclose(f.t, [0.0, 2e-4, 4e-4], atol=1e-15)
    np.testing.assert_allclose(f.v_north, [0.0, 1 / 3.6, 1 / 3.6], atol=1e-15)
    np.testing.assert_allclose(f.v_up, [0.0, -0.5 / 3.6, -0.5 / 3.6], atol=1e-15)
    np.testing.assert_allclose(f.height, [0.0, 0.1 * 0.3048, 0.2 * 0.3048], atol=1e-9)
    assert not f.has_gnss and not f.has_airflow


def test_preset_override(test_data):
    data = (test_data / "dji" / "merged_m600p_layout.csv").read_bytes()
    f = parse_flight_log(data, "m.csv", {"preset": "nmt-m600p", "utc_offset_h": 0})
    assert f.start_utc == datetime(2023, 4, 19, 7, 10, 5, 500000, tzinfo=UTC)


def test_minimal_mapping_derives_vertical(test_data):
    data = (test_data / "dji" / "merged_m600p_layout.csv").read_bytes()
    f = parse_flight_log(data, "m.csv", {"time": "Seconds", "v_north": "Vx", "v_east": "Vy"})
    assert f.height.tolist() == [0.0, 0.0, 0.0] and f.yaw.tolist() == [0.0, 0.0, 0.0]
    assert any("yaw set to 0" in w for w in f.warnings)


@pytest.mark.parametrize(
    "mapping,field",
    [
        ({"time": "Seconds", "v_north": "Vx", "v_east": "Vy", "colour": "red"}, "mapping.colour"),
        ({"time": "Seconds", "v_north": "Vx"}, "mapping.v_east"),
        ({"time": "Seconds", "v_north": "Vx", "v_east": "Vy", "speed_unit": "furlong/s"}, "mapping.speed_unit"),
        ({"preset": "nope"}, "mapping.preset"),
        ("{not json", "mapping"),
        ("[1, 2]", "mapping"),
        ({"time": "Seconds", "v_north": "Vx", "v_east": "Vy", "airflow_right": "Um"}, "mapping.airflow_right"),
    ],
)
def test_bad_mappings(test_data, mapping, field):
    data = (test_data / "dji" / "merged_m600p_layout.csv").read_bytes()
    with pytest.raises(RequestError) as info:
        parse_flight_log(data, "m.csv", mapping)
    assert info.value.field == field


def test_mapped_column_absent_and_bad_value(test_data):
    data = (test_data / "dji" / "merged_m600p_layout.csv").read_bytes()
    with pytest.raises(ParseError) as info:
        parse_flight_log(data, "m.csv", {"time": "Seconds", "v_north": "Vnorth", "v_east": "Vy"})
    assert info.value.line == 1 and "'Vnorth'" in info.value.message
    bad = data.replace(b",1.0,1.0,0.5,", b",1.0,oops,0.5,")
    with pytest.raises(ParseError) as info:
        parse_flight_log(bad, "m.csv", "nmt-m600p")
    assert (info.value.line, info.value.column) == (4, "Vy")


def test_overflow_after_unit_conversion_names_the_line(test_data):
    data = (test_data / "dji" / "merged_m600p_layout.csv").read_bytes()
    bad = data.replace(b",1155.1,90", b",1155.1,1e307")  # 1e307 rad is more than a float64 in degrees
    with pytest.raises(ParseError) as info:
        parse_flight_log(bad, "m.csv", {"preset": "nmt-m600p", "yaw_unit": "rad"})
    assert info.value.line == 3 and "out of range" in info.value.message


def _moving_corr(f):
    moving = np.hypot(f.v_north, f.v_east) > MOVING_MS
    return (np.corrcoef(f.v_north[moving], f.airflow_north[moving])[0, 1],
            np.corrcoef(f.v_east[moving], f.airflow_east[moving])[0, 1])


@pytest.mark.parametrize("flight", [1, 100, 201])
def test_cmu_airflow_opposes_the_motion(realdata, flight):
    f = read_flight_log(realdata / "cmu-m100-energy" / f"flight_{flight}.csv", "cmu-m100")
    assert f.aircraft == "Matrice 100"
    assert f.airflow_meta.aligned_by == "merged" and f.airflow_meta.samples_valid == f.samples
    corr_n, corr_e = _moving_corr(f)
    assert corr_n < CMU_AIRFLOW_CORR_MAX and corr_e < CMU_AIRFLOW_CORR_MAX, (corr_n, corr_e)
    # the convention is what makes it so: "towards" turns the same reading into +corr
    towards = read_flight_log(realdata / "cmu-m100-energy" / f"flight_{flight}.csv",
                              {"preset": "cmu-m100", "airflow_angle_convention": "towards"})
    np.testing.assert_allclose(_moving_corr(towards), (-corr_n, -corr_e), atol=1e-12)


def test_cmu_declination_offset_improves_the_weakest_flight(realdata):
    # flight 100, north axis: -0.78 with the magnetic angle as is, -0.84 with the -9.4 deg declination
    path = realdata / "cmu-m100-energy" / "flight_100.csv"
    magnetic = _moving_corr(read_flight_log(path, {"preset": "cmu-m100", "airflow_angle_offset_deg": 0}))
    true_north = _moving_corr(read_flight_log(path, "cmu-m100"))
    assert true_north[0] < magnetic[0] - 0.03 and true_north[1] < magnetic[1]


@pytest.mark.parametrize("flight", [211, 216])
def test_cmu_flights_that_never_leave_the_ground_still_parse(realdata, flight):
    f = read_flight_log(realdata / "cmu-m100-energy" / f"flight_{flight}.csv", "cmu-m100")
    assert f.samples > 100 and f.has_airflow and f.aircraft == "Matrice 100"
    assert np.max(np.hypot(f.v_north, f.v_east)) < MOVING_MS  # no moving sample: nothing to correlate


def test_speed_angle_airflow_by_hand(test_data):
    data = (test_data / "dji" / "speed_angle_airflow.csv").read_bytes()
    base = {"time": "t", "v_north": "vn", "v_east": "ve", "yaw": "yaw",
            "airflow_speed": "spd", "airflow_angle": "ang", "airflow_angle_convention": "from"}
    f = parse_flight_log(data, "a.csv", base)
    # 2 m/s from 0 / 90 / 180 / 270 deg; the yaw (0..135 deg) plays no part: the angle is earth-frame
    np.testing.assert_allclose(f.airflow_north[:4], [-2.0, 0.0, 2.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(f.airflow_east[:4], [0.0, -2.0, 0.0, 2.0], atol=1e-12)
    # a negative speed and an empty angle are invalid samples, never wind
    assert f.airflow_valid.tolist() == [True, True, True, True, False, False]
    assert f.airflow_meta.samples_valid == 4 and f.airflow_meta.samples_invalid == 2
    assert f.airflow_meta.aligned_by == "merged" and f.aircraft is None
    towards = parse_flight_log(data, "a.csv", {**base, "airflow_angle_convention": "towards"})
    np.testing.assert_allclose(towards.airflow_north[:4], -f.airflow_north[:4], atol=1e-12)
    # offset +90 deg: "from 0" becomes "from 90"; airflow_unit applies to the speed only
    turned = parse_flight_log(data, "a.csv", {**base, "airflow_angle_offset_deg": 90, "airflow_unit": "km/h"})
    np.testing.assert_allclose(turned.airflow_north[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(turned.airflow_east[0], -2.0 / 3.6, atol=1e-12)


def test_aircraft_constant_is_copied(test_data):
    data = (test_data / "dji" / "merged_m600p_layout.csv").read_bytes()
    assert parse_flight_log(data, "m.csv", "nmt-m600p").aircraft == "Matrice 600 Pro"
    f = parse_flight_log(data, "m.csv", {"preset": "nmt-m600p", "aircraft": "  Matrice 600  "})
    assert f.aircraft == "Matrice 600"  # spaces trimmed, text kept as given
    assert parse_flight_log(data, "m.csv", {"time": "Seconds", "v_north": "Vx", "v_east": "Vy"}).aircraft is None


SPEED_ANGLE = {"time": "t", "v_north": "vn", "v_east": "ve", "airflow_speed": "spd", "airflow_angle": "ang",
               "airflow_angle_convention": "from"}


@pytest.mark.parametrize(
    "changes,field",
    [
        ({"airflow_right": "spd", "airflow_forward": "ang"}, "mapping.airflow_speed"),  # both kinds at once
        ({"airflow_angle": None}, "mapping.airflow_speed"),
        ({"airflow_angle_convention": None}, "mapping.airflow_angle_convention"),
        ({"airflow_angle_convention": "to"}, "mapping.airflow_angle_convention"),
        ({"airflow_angle_offset_deg": "-9"}, "mapping.airflow_angle_offset_deg"),
        ({"airflow_angle_offset_deg": float("nan")}, "mapping.airflow_angle_offset_deg"),
        ({"airflow_angle_offset_deg": True}, "mapping.airflow_angle_offset_deg"),
        ({"aircraft": 600}, "mapping.aircraft"),
        ({"aircraft": " "}, "mapping.aircraft"),
    ],
)
def test_bad_speed_angle_mappings(test_data, changes, field):
    data = (test_data / "dji" / "speed_angle_airflow.csv").read_bytes()
    mapping = {k: v for k, v in {**SPEED_ANGLE, **changes}.items() if v is not None}
    with pytest.raises(RequestError) as info:
        parse_flight_log(data, "a.csv", mapping)
    assert info.value.field == field


def test_both_airflow_kinds_error_names_the_fields(test_data):
    data = (test_data / "dji" / "speed_angle_airflow.csv").read_bytes()
    with pytest.raises(RequestError) as info:
        parse_flight_log(data, "a.csv", {**SPEED_ANGLE, "airflow_right": "spd", "airflow_forward": "ang"})
    assert "airflow_right" in info.value.message and "airflow_speed" in info.value.message


@pytest.mark.parametrize(("typed", "meant"), [("nmt", "nmt-m600p"), ("cmu-m600", "cmu-m100"), ("CMU_M100", "cmu-m100")])
def test_a_misspelt_preset_is_named_with_the_nearest_one(typed, meant):
    """Not a JSON parser's complaint about character 1: the name typed, and the preset it resembles."""
    with pytest.raises(RequestError) as exc:
        parse_flight_log(b"time,x\n0,1\n", "merge.csv", mapping=typed)
    assert exc.value.field == "mapping"
    assert f"unknown preset {typed!r}" in str(exc.value) and f"did you mean {meant!r}" in str(exc.value)
