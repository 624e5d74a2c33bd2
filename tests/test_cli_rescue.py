"""``homewind rescue|sweep|evaluate`` through the real entry point on the bundled samples."""

from __future__ import annotations

import json

import pytest

from homewind.cli import main
from tests.conftest import SAMPLES

STEADY = [str(SAMPLES / "steady" / "flight.csv"), "--anemometer", str(SAMPLES / "steady" / "anemometer.txt")]


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def test_rescue_table_and_json(capsys):
    code, out, err = _run(capsys, ["rescue", *STEADY, "--draws", "3", "--method", "replay", "triangle"])
    assert code == 0 and err == ""
    assert "GNSS lost at" in out and "median m" in out
    assert [line.split()[0] for line in out.splitlines()[2:4]] == ["replay", "triangle"]
    code, out, _ = _run(capsys, ["rescue", *STEADY, "--draws", "2", "--method", "wpm", "--alpha", "0.7", "--beta",
                                 "0.3", "--sign", "minus", "--gamma", "0.9,1.1", "--set", "tau_v_s=0",
                                 "--set", "calibration_k=null", "--json"])
    data = json.loads(out)
    assert data["results"][0]["params"]["alpha"] == 0.7 and data["results"][0]["params"]["sign"] == "minus"
    assert (data["scenario"]["gamma_lo"], data["scenario"]["gamma_hi"], data["scenario"]["tau_v_s"]) == (0.9, 1.1, 0.0)
    code, out, _ = _run(capsys, ["rescue", *STEADY, "--draws", "1", "--method", "bearing", "--wind", "3,-4",
                                 "--loss-time", "100", "--seed", "5", "--json"])
    data = json.loads(out)
    sc = data["scenario"]
    assert (sc["wind_source"], sc["wind_north"], sc["wind_east"], sc["seed"]) == ("constant", 3.0, -4.0, 5)
    assert abs(data["loss"]["time_s"] - 100.0) <= 0.1 + 1e-9  # snapped to the 0.2 s return grid


def test_rescue_paper_preset_lands_at_zero_from_the_cli(capsys):
    code, out, _ = _run(capsys, ["rescue", *STEADY, "--preset", "paper", "--method", "replay", "wpm", "--alpha",
                                 "0.6", "--beta", "0.4", "--draws", "1", "--json"])
    assert code == 0
    assert all(r["landing_error_m"]["max"] < 1e-6 for r in json.loads(out)["results"])  # rounding, see test_paper


def test_sweep_paper_settings_and_grid(capsys):
    code, out, _ = _run(capsys, ["sweep", *STEADY, "--preset", "paper", "--gamma", "2,3", "--draws", "2",
                                 "--alphas", "0.8:1:0.1", "--betas", "0:0.2:0.1", "--paper-settings"])
    assert code == 0
    lines = out.splitlines()
    assert "paper's settings" in lines[1] and len(lines) == 6  # title, header, four settings
    code, out, _ = _run(capsys, ["sweep", *STEADY, "--preset", "paper", "--draws", "2", "--alphas", "0.8:1:0.1",
                                 "--betas", "0:0.2:0.1", "--json"])
    data = json.loads(out)
    assert data["alphas"] == [0.8, 0.9, 1.0] and len(data["median_error_m"]) == 3


def test_evaluate_two_logs(capsys):
    logs = [str(SAMPLES / name / "flight.csv") for name in ("calm", "steady")]
    code, out, _ = _run(capsys, ["evaluate", *logs, "--draws", "2", "--method", "replay", "bearing"])
    assert code == 0 and "pooled over 2 flights" in out
    code, out, _ = _run(capsys, ["evaluate", *logs, "--draws", "2", "--method", "replay", "--json"])
    assert [p["flights"] for p in json.loads(out)["pooled"]] == [2]


@pytest.mark.parametrize("argv,needle", [
    (["rescue", *STEADY, "--draws", "many"], "--draws"),
    (["rescue", *STEADY, "--set", "kappa=7"], "--set kappa: "),
    (["rescue", *STEADY, "--set", "nonsense"], "--set"),
    (["rescue", *STEADY, "--gamma", "1"], "--gamma"),
    (["rescue", *STEADY, "--method", "teleport"], "--method: "),
    (["rescue", *STEADY, "--loss-time", "99999"], "--loss-time: "),
    (["sweep", *STEADY, "--alphas", "1:0"], "--alphas: "),
    (["rescue", "no-such-file.csv"], "no-such-file.csv"),
])
def test_bad_input_exits_2_with_one_line(capsys, argv, needle):
    """One line naming what was typed: the option (``--set FIELD`` for a simulator field), not the API's field."""
    code, out, err = _run(capsys, argv)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and needle in err


M600 = "nmt-m600p-trisonica/20230419-Flight0_merge.csv"
CMU = "cmu-m100-energy/flight_1.csv"
P4P = "dji-txtlog2csv-p4p/test_drone_log.csv"
M300_EXCERPT = "flightreader-m300-excerpt/DJIFlightRecord_2023-11-01_14-04-35.head_excerpt.csv"


def test_split_log_arg(tmp_path):
    from homewind.cli.rescue import split_log_arg

    assert split_log_arg("merge.csv::nmt-m600p") == ("merge.csv", None, "nmt-m600p")
    assert split_log_arg("f.csv+a.txt::cmu-m100") == ("f.csv", "a.txt", "cmu-m100")
    assert split_log_arg("f.csv+a.txt") == ("f.csv", "a.txt", None)
    assert split_log_arg("plain.csv") == ("plain.csv", None, None)
    odd = tmp_path / "flight+1.csv"  # an existing file whose name holds a '+' is a log, not LOG+ANEMOMETER
    odd.write_text("x")
    assert split_log_arg(f"{odd}::cmu-m100") == (str(odd), None, "cmu-m100")


def test_evaluate_per_log_mappings_and_skips_an_unrescuable_log(capsys, realdata):
    """An M600 and a CMU flight, each with its own mapping, and the 2-row M300 excerpt (skipped)."""
    logs = [str(realdata / M300_EXCERPT), f"{realdata / M600}::nmt-m600p", f"{realdata / CMU}::cmu-m100"]
    code, out, err = _run(capsys, ["evaluate", *logs, "--draws", "2", "--method", "replay", "triangle", "--json"])
    assert code == 0, err
    data = json.loads(out)
    names = [f["flight"] for f in data["flights"]]
    assert names == [str(realdata / M300_EXCERPT), str(realdata / M600), str(realdata / CMU)]
    skipped = data["flights"][0]
    assert skipped["results"] == [] and "never more than 0.0 m from its takeoff point" in skipped["error"]["message"]
    assert all(len(f["results"]) == 2 for f in data["flights"][1:])
    assert [p["flights"] for p in data["pooled"]] == [2, 2]
    code, out, _ = _run(capsys, ["evaluate", *logs, "--draws", "1", "--method", "triangle", "--preset", "paper"])
    assert code == 0 and "skipped: " in out and "pooled over 2 flights (1 skipped)" in out
    # a log with no airflow at all (no anemometer; its attitude only hovers, so no wind from it either):
    # triangle integrates its commands and arrives (paper's protocol)
    code, out, _ = _run(capsys, ["rescue", str(realdata / P4P), "--preset", "paper", "--method", "triangle",
                                 "--draws", "1", "--json"])
    tri = json.loads(out)["results"][0]
    assert "commanded air velocity" in tri["note"]
    assert tri["finished_rate"] == 1.0 and tri["landing_error_m"]["max"] < 2.0  # within r_home (2 m) of home


def test_evaluate_only_unrescuable_logs_exits_2_naming_each(capsys, realdata):
    code, out, err = _run(capsys, ["evaluate", str(realdata / M300_EXCERPT), "--draws", "1"])
    assert code == 2 and out == "" and M300_EXCERPT.split("/")[1] in err


def test_evaluate_log_plus_anemometer(capsys):
    """steady+anemometer has an anemometer, calm alone gets its airflow from its attitude: each LASSO trains on
    the other flight, and the anemometer is attached to steady only."""
    calm = str(SAMPLES / "calm" / "flight.csv")
    steady = f"{SAMPLES / 'steady' / 'flight.csv'}+{SAMPLES / 'steady' / 'anemometer.txt'}"
    code, out, err = _run(capsys, ["evaluate", calm, steady, "--draws", "1", "--method", "lasso", "--json"])
    assert code == 0, err
    data = json.loads(out)
    assert [f["flight"] for f in data["flights"]] == [calm, str(SAMPLES / "steady" / "flight.csv")]
    assert data["pooled"][0]["flights"] == 2


def test_sweep_on_a_log_without_airflow_prints_no_numpy_warning():
    """The real entry point in a fresh interpreter with every warning an error (no anemometer: no airflow)."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-W", "error", "-m", "homewind", "sweep",
                           str(SAMPLES / "calm" / "flight.csv"), "--draws", "3", "--alphas", "0.8:1:0.1",
                           "--betas", "0:0.2:0.1"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert "wpm sweep" in proc.stdout


def test_rescue_loss_sweep_json_and_table(capsys):
    code, out, err = _run(capsys, ["rescue", *STEADY, "--loss-sweep", "5", "--draws", "2", "--method", "replay",
                                   "triangle", "--json"])
    assert code == 0, err
    data = json.loads(out)
    ls = data["loss_sweep"]
    assert data["scenario"]["preset"] == "physical" and len(ls["instants"]) == 5
    inst = ls["instants"][0]
    assert {"time_s", "distance_m"} <= set(inst)
    assert {"method", "median_error_m", "e_over_d_median"} <= set(inst["results"][0])
    assert {"method", "e_over_d_median", "e_over_d_p90", "share_within_20m"} <= set(ls["summary"][0])
    code, out, _ = _run(capsys, ["rescue", *STEADY, "--loss-sweep", "--draws", "1", "--method", "flow"])
    assert code == 0 and "GNSS lost at 60 moments" in out and out.splitlines()[2].split()[0] == "flow"


@pytest.mark.parametrize("argv,field", [
    (["--loss-sweep", "many"], "--loss-sweep"),
    (["--loss-sweep", "0"], "--loss-sweep: "),
    (["--preset", "storm"], "--preset"),
    (["--set", "flow_height_m=0"], "--set flow_height_m: "),
])
def test_bad_rescue_flags_exit_2_naming_the_field(capsys, argv, field):
    code, out, err = _run(capsys, ["rescue", *STEADY, "--draws", "1", *argv])
    assert code == 2 and out == "" and field in err


def test_evaluate_loss_sweep_pools_e_over_d(capsys):
    logs = [f"{SAMPLES / name / 'flight.csv'}+{SAMPLES / name / 'anemometer.txt'}" for name in ("steady", "gusty")]
    code, out, err = _run(capsys, ["evaluate", *logs, "--loss-sweep", "4", "--draws", "2", "--method", "triangle",
                                   "--json"])
    assert code == 0, err
    pooled = json.loads(out)["pooled"][0]
    assert pooled["instants"] == 8 and pooled["e_over_d_median"] is not None and "e_over_d_p90" in pooled


def test_evaluate_on_a_local_dask_cluster_gives_the_in_process_numbers(capsys, tmp_path):
    """``--scheduler local:1``: a real one-worker cluster reads the logs and flies them; same JSON, same bundle."""
    logs = [f"{SAMPLES / n / 'flight.csv'}+{SAMPLES / n / 'anemometer.txt'}" for n in ("steady", "gusty")]
    argv = ["evaluate", *logs, "--draws", "3", "--method", "replay", "triangle", "lasso", "--json"]
    code, here, err = _run(capsys, [*argv, "--bundle", str(tmp_path / "here.json")])
    assert code == 0, err
    code, there, err = _run(capsys, [*argv, "--scheduler", "local:1", "--bundle", str(tmp_path / "there.json")])
    assert code == 0, err
    assert json.loads(there) == json.loads(here)
    inputs = [json.loads((tmp_path / f).read_text())["inputs"] for f in ("here.json", "there.json")]
    assert inputs[0] == inputs[1]


def test_evaluate_on_a_cluster_refuses_a_bad_scheduler_and_a_missing_file(capsys):
    log = str(SAMPLES / "calm" / "flight.csv")
    code, _, err = _run(capsys, ["evaluate", log, "--scheduler", "local:x"])
    assert code == 2 and "scheduler" in err
    code, _, err = _run(capsys, ["evaluate", log, "/nowhere/flight.csv", "--scheduler", "local:1"])
    assert code == 2 and "/nowhere/flight.csv" in err


def test_airflow_attitude_from_the_cli_and_its_bundle_replays(capsys, tmp_path, realdata):
    """``--airflow attitude``: the CMU flight flies on the wind from its attitude, and the bundle says so."""
    log = str(realdata / "cmu-m100-energy" / "flight_6.csv")
    argv = ["rescue", log, "--mapping", "cmu-m100", "--draws", "5", "--method", "flow", "triangle", "--json"]
    code, auto, err = _run(capsys, argv)
    assert code == 0, err
    bundle = tmp_path / "att.json"
    code, att, err = _run(capsys, [*argv, "--airflow", "attitude", "--bundle", str(bundle)])
    assert code == 0, err
    auto, att = json.loads(auto), json.loads(att)
    assert att["scenario"]["wind_source"] == "recorded" == auto["scenario"]["wind_source"]
    assert att["results"][0]["landing_error_m"]["median"] != auto["results"][0]["landing_error_m"]["median"]
    assert json.loads(bundle.read_text())["inputs"][0]["load_params"]["airflow"] == "attitude"
    code, out, err = _run(capsys, ["replay", str(bundle), log])
    assert code == 0, err + out
    code, _, err = _run(capsys, ["rescue", *STEADY, "--airflow", "none"])
    assert code == 2 and err.startswith("--airflow: ")
