"""`homewind analyze` through a real subprocess, on the real public logs and on bad inputs."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import MINI2_DRIFT_MAX_M

REPO = Path(__file__).resolve().parents[1]
MINI2 = "airdata-robbrennan/mini-2-Sep-5th-2021-07-23PM-Flight-Airdata.csv"
MINI2_RAW = "airdata-robbrennan/mini-2-DJIFlightRecord_2021-09-05_19-23-47.txt"
P4P = "dji-txtlog2csv-p4p/test_drone_log.csv"
M600 = "nmt-m600p-trisonica/20230419-Flight0_merge.csv"

# the analyze JSON of docs/architecture.md, key by key, with the types each value may take
NUM = (int, float)
OPT_NUM = (int, float, type(None))
SHAPE = {
    "flight": {"dialect": str, "record_version": (int, type(None)), "aircraft": (str, type(None)), "samples": int, "duration_s": NUM, "rate_hz": NUM, "has_gnss": bool,
               "has_airflow": bool, "has_attitude": bool, "attitude_columns": list,
               "airflow_source": (str, type(None)), "warnings": list},
    "forward": {"path_length_m": NUM, "max_distance_m": NUM, "drift_max_m": OPT_NUM, "drift_final_m": OPT_NUM,
                "drift_rms_m": OPT_NUM, "drift_max_pct": OPT_NUM, "drift_final_pct": OPT_NUM,
                "drift_rms_pct": OPT_NUM, "loss_time_default_s": NUM},
    "airflow": {"samples_valid": int, "samples_invalid": int, "lag_s": OPT_NUM, "lag_score": OPT_NUM,
                "corr_north": OPT_NUM, "corr_east": OPT_NUM, "calibration_k": NUM, "wind_mean_north": OPT_NUM,
                "wind_mean_east": OPT_NUM, "wind_mean_calibrated_north": OPT_NUM,
                "wind_mean_calibrated_east": OPT_NUM, "source": str,
                # issue 9: the tilt law's fit (attitude source) or the attitude wind beside an anemometer
                "fit?": dict, "attitude_comparison?": dict},
    "checks": {"axis": {"best": str, "current_rms_m": OPT_NUM, "best_rms_m": OPT_NUM, "warning": (str, type(None))},
               "reread": (dict, type(None)),
               # issue 10: per-axis scale of GNSS vs the velocities, the drift verdict, the overall verdict
               "scale": {"state": str, "north": (dict, type(None)), "east": (dict, type(None)), "window_s": NUM,
                         "tolerance": NUM, "warning": (str, type(None))},
               "drift": {"state": str, "floor_m": NUM, "limit_pct": NUM, "warning": (str, type(None))},
               "verdict": str, "reasons": list},
}


def run_cli(*args: str | Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "homewind", "analyze", *map(str, args)],
        capture_output=True, text=True, cwd=REPO, timeout=120,
    )


def check_shape(obj, shape, where="") -> None:
    """Exact keys (a key written "name?" may be absent), each of its type; floats finite."""
    assert isinstance(obj, dict), where
    required = {k for k in shape if not k.endswith("?")}
    allowed = required | {k[:-1] for k in shape if k.endswith("?")}
    assert required <= set(obj) <= allowed, f"{where}: keys {sorted(obj)} vs {sorted(shape)}"
    for key, spec in shape.items():
        key = key.rstrip("?")
        if key not in obj:
            continue
        if isinstance(spec, dict):
            check_shape(obj[key], spec, f"{where}.{key}")
        else:
            assert isinstance(obj[key], spec), f"{where}.{key} = {obj[key]!r}"
            if isinstance(obj[key], float):
                assert math.isfinite(obj[key])


def test_mini2_json(realdata):
    proc = run_cli(realdata / MINI2, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    # no anemometer: the airflow is the attitude's (issue 9), with its fit
    check_shape(out, SHAPE)
    assert out["flight"]["airflow_source"] == "attitude" and out["airflow"]["source"] == "attitude"
    assert {"r2", "rms_m_s"} <= set(out["airflow"]["fit"])
    assert out["flight"]["dialect"] == "airdata" and out["flight"]["has_gnss"] is True
    assert out["forward"]["drift_max_m"] <= MINI2_DRIFT_MAX_M
    assert out["checks"]["axis"]["best"] == "as logged" and out["checks"]["axis"]["warning"] is None


def test_m600_json_with_preset(realdata):
    proc = run_cli(realdata / M600, "--mapping", "nmt-m600p", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    check_shape(out, SHAPE)
    assert out["flight"]["has_airflow"] is True
    air = out["airflow"]
    assert air["corr_north"] <= -0.8 and air["corr_east"] <= -0.8  # SOURCES.md: ≈ -0.91
    assert 0.3 <= air["calibration_k"] <= 2.0
    # issue acceptance: mean wind ≈ 6–7 m/s towards north while moving (SOURCES.md, w = v + a:
    # 6.9 N, 1.1 E); the calibrated estimate (k ≈ 0.74) is smaller and reported beside it
    assert 6.0 <= air["wind_mean_north"] <= 7.0
    assert air["wind_mean_east"] == pytest.approx(1.1, abs=0.3)
    assert 0.7 <= air["calibration_k"] <= 0.8  # DESIGN §3.3: real data gives k ≈ 0.7–0.8
    assert 3.0 < air["wind_mean_calibrated_north"] < air["wind_mean_north"]


def test_mapping_from_a_json_file(realdata, tmp_path):
    # the preset spelled out as a JSON file must give the same answer as the preset name
    from homewind.ingest.mapped import PRESETS

    preset = PRESETS["nmt-m600p"]
    spelled = preset if isinstance(preset, dict) else preset.to_dict()
    path = tmp_path / "m600-mapping.json"
    path.write_text(json.dumps(spelled))
    by_file = run_cli(realdata / M600, "--mapping", path, "--json")
    by_name = run_cli(realdata / M600, "--mapping", "nmt-m600p", "--json")
    assert by_file.returncode == 0, by_file.stderr
    assert json.loads(by_file.stdout)["forward"] == json.loads(by_name.stdout)["forward"]


def test_human_table_has_units(realdata):
    proc = run_cli(realdata / P4P)
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    assert "path length" in text and " m" in text and "default GNSS-loss time" in text and " s" in text
    assert "drift vs GNSS, max" in text


def expect_bad_input(proc: subprocess.CompletedProcess, *needles: str) -> str:
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for needle in needles:
        assert needle.lower() in lines[0].lower(), lines[0]
    return lines[0]


def test_raw_dji_record_is_refused_with_advice(realdata):
    line = expect_bad_input(run_cli(realdata / MINI2_RAW, "--json"), Path(MINI2_RAW).name)
    assert "csv" in line.lower()


def test_empty_file(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_bytes(b"")
    expect_bad_input(run_cli(path, "--json"), "empty.csv:1:")


def test_missing_file(tmp_path):
    expect_bad_input(run_cli(tmp_path / "nope.csv"), "nope.csv")


def test_bad_mapping_json(realdata):
    expect_bad_input(run_cli(realdata / M600, "--mapping", '{"time": ', "--json"), "--mapping:1:")


@pytest.mark.parametrize("order", ["S,D,W", "S,D,U,V,1x"])
def test_bad_anemometer_order(realdata, order):
    expect_bad_input(run_cli(realdata / MINI2, "--anemometer-order", order), "--anemometer-order")


# -- issue 10: the real-world classes through the command line ---------------------------------------

RW = REPO / "tests" / "data" / "realworld"


@pytest.mark.parametrize(("name", "dialect", "version"), [("litchi_imperial.csv", "litchi", None),
                                                          ("djiparsetxt.csv", "djiparsetxt", None),
                                                          ("raw_v8.txt", "dji-txt", 8)])
def test_new_dialects_json(name, dialect, version):
    proc = run_cli(RW / name, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    check_shape(out if out["airflow"] is not None else {k: v for k, v in out.items() if k != "airflow"},
                SHAPE if out["airflow"] is not None else {k: v for k, v in SHAPE.items() if k != "airflow"})
    assert out["flight"]["dialect"] == dialect and out["flight"]["record_version"] == version


def test_real_phantom3_raw_record_json(realdata):
    proc = run_cli(realdata / "dji-raw-txt" / "phantom3_0.txt", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["flight"]["dialect"] == "dji-txt" and out["flight"]["record_version"] == 8
    assert out["forward"]["drift_max_pct"] <= 2.0 and out["checks"]["scale"]["state"] == "ok"


def test_table_shows_the_checks_verdict():
    proc = run_cli(RW / "shifted_latitude.csv")
    assert proc.returncode == 0, proc.stderr
    assert "verdict of the checks         reject" in proc.stdout
    assert "east 0.672" in proc.stdout and "scale check: GNSS moves 0.67" in proc.stdout


def test_reread_convention_from_the_command_line():
    proc = run_cli(RW / "hover.csv", "--mapping", '{"convention": "x/y swapped"}', "--json")
    assert proc.returncode == 0, proc.stderr
    assert any("re-read as asked" in w for w in json.loads(proc.stdout)["flight"]["warnings"])


@pytest.mark.parametrize(("name", "needle"), [("dji_video.srt", "dji_video.srt:2: this is a video subtitle file"),
                                              ("raw_v13_encrypted.txt", "format version 13, encrypted"),
                                              ("trisonica_datalogger.txt", "anemometer")])
def test_real_world_refusals_on_stderr(name, needle):
    expect_bad_input(run_cli(RW / name, "--json"), needle)


def test_subtitles_given_as_anemometer_are_refused(realdata):
    expect_bad_input(run_cli(realdata / MINI2, "--anemometer", RW / "dji_video.srt", "--anemometer-rate", "5"),
                     "dji_video.srt:2:", "subtitle")


def test_utc_offset_gives_a_local_clock_its_zone(realdata):
    """TXTlogToCSV's local clock: without --utc-offset the warning asks for it; with it, no warning."""
    log = realdata / "dji-txtlog2csv-p4p" / "test_drone_log.csv"
    plain = json.loads(run_cli(log, "--json").stdout)
    asked = [w for w in plain["flight"]["warnings"] if "--utc-offset" in w]
    assert len(asked) == 1 and "starts 2018-07-04 09:19:31.403 local" in asked[0]
    zoned = json.loads(run_cli(log, "--utc-offset", "-7", "--json").stdout)
    assert not any("--utc-offset" in w for w in zoned["flight"]["warnings"])
    bad = run_cli(log, "--utc-offset", "15")
    assert bad.returncode == 2 and bad.stderr.startswith("--utc-offset: ") and bad.stdout == ""
