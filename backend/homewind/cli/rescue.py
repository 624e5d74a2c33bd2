"""``homewind rescue|sweep|evaluate``: fly the return methods on a flight log and report landing errors.

``rescue LOG`` flies the methods (default all) under a preset (default ``physical``)
and prints one row per method; ``sweep LOG`` prints the wpm α/β grid of median landing
errors (``--paper-settings``: the paper's four settings and their landing points);
``evaluate LOG...`` runs every flight and pools the draws (each LOG may be written
``LOG[+ANEMOMETER][::MAPPING]``, see :func:`split_log_arg`; a flight that cannot be
rescued is skipped with its reason). ``--loss-sweep [N]`` (rescue, evaluate) flies from N
loss moments spread over the flight instead of one (DESIGN §6.1). ``--json`` prints the
shapes of docs/architecture.md; ``--bundle FILE`` writes the replayable bundle
(``homewind replay``). A flag left out takes the defaults table of
:mod:`homewind.service.rescue` (the API's and the dashboard's too). Bad input: exit 2 and
one line on stderr. Numbers are validated here (not by argparse) so every error is a
single ``field: what`` line; progress goes to stderr on a terminal only (:mod:`.progress`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from homewind.cli import progress
from homewind.core.method_ids import METHODS
from homewind.core.scenario import FIELDS, PRESETS
from homewind.errors import RequestError
from homewind.service.defaults import AIRFLOW_CHOICES, DEFAULTS, EVALUATE_DEFAULTS

LOG_HELP = ("flight-log CSVs (DJI export or mapped CSV); write LOG::MAPPING to give one log its own column "
            "mapping (merge.csv::nmt-m600p, flight_1.csv::cmu-m100) and LOG+ANEMOMETER to attach a TriSonica "
            "log (flight.csv+anemometer.txt); --mapping is the default for logs without ::MAPPING")
PRESET_HELP = ("simulation preset: physical = the wind this log recorded after the loss pushes the drone (the "
               "realistic case); paper = the paper's evaluation, where wind moves nothing; stress = an invented "
               "wind change of ±20 %% at the loss, for what-if questions (default %(default)s)")
AIRFLOW_HELP = ("which airflow the drone has: auto = the anemometer where one flew, else the wind from the attitude; "
                "attitude = the wind from the attitude even when an anemometer flew (what a drone without one "
                "knows); none = no airflow (default auto)")
UTC_OFFSET_HELP = ("the zone of the log's local wall clock in hours (FlightReader and TXTlogToCSV export local time "
                   "without a zone), e.g. -7 for Mountain time in summer: the log's UTC start is then known")
FIELDS_EPILOG = ("simulator fields for --set FIELD=VALUE (null = the automatic value): "
                 + ", ".join(f.name for f in FIELDS) + ". Their units, ranges and meaning: GET /api/presets "
                 "of `homewind serve` (or its /docs).")
LOSS_EPILOG = ("Without --loss-time, GNSS is lost at the moment the drone is farthest from home. "
               "A flag left out takes the same default as the API and the dashboard.")
EXAMPLES = {
    "rescue": "examples:\n  homewind rescue samples/steady/flight.csv --anemometer samples/steady/anemometer.txt\n"
              "  homewind rescue flight.csv --preset paper --method replay wpm --alpha 0.95 --beta 0.05 --draws 1\n"
              "  homewind rescue flight.csv --loss-sweep 60 --draws 50 --bundle steady.bundle.json",
    "sweep": "examples:\n  homewind sweep samples/gusty/flight.csv --anemometer samples/gusty/anemometer.txt "
             "--preset paper --paper-settings\n  homewind sweep flight.csv --alphas 0.8:1:0.05 --betas 0:0.2:0.05",
    "evaluate": "examples:\n  homewind evaluate a.csv+a.txt b.csv+b.txt --method triangle flow lasso\n"
                "  homewind evaluate flight_*.csv --mapping cmu-m100 --loss-sweep --draws 20",
}


def _common(p: argparse.ArgumentParser, *, many: bool = False) -> None:
    if many:
        p.add_argument("logs", metavar="LOG[+ANEMOMETER][::MAPPING]", nargs="+", help=LOG_HELP)
    else:
        p.add_argument("log", metavar="LOG", help="flight-log CSV (a DJI export or a mapped research CSV)")
        p.add_argument("--anemometer", metavar="FILE", help="TriSonica Mini log flown on the drone")
    p.add_argument("--clock-offset", default="0", metavar="SECONDS",
                   help="seconds added to the anemometer's clock before it is aligned to the flight (default 0)")
    p.add_argument("--mapping", metavar="PRESET_OR_JSON",
                   help="column mapping for merged research CSVs: nmt-m600p, cmu-m100, a JSON object or a JSON file"
                        + (" (for logs without ::MAPPING)" if many else ""))
    p.add_argument("--airflow", choices=AIRFLOW_CHOICES, default="auto", help=AIRFLOW_HELP)
    p.add_argument("--utc-offset", metavar="HOURS", help=UTC_OFFSET_HELP)
    p.add_argument("--preset", choices=PRESETS, default=None, help=PRESET_HELP.replace("%(default)s",
                                                                                        DEFAULTS["preset"]))
    p.add_argument("--alpha", metavar="A", help=f"wpm α: weight of the reversed forward speed (default {DEFAULTS['alpha']})")
    p.add_argument("--beta", metavar="B", help=f"wpm β: weight of the airflow ratio (default {DEFAULTS['beta']})")
    p.add_argument("--sign", choices=("plus", "minus"), default=None,
                   help="wpm sign: plus = the paper's Algorithm 1, minus = its eq. 6 (default plus)")
    p.add_argument("--epsilon", metavar="E", help="wpm: ignore airflow readings below E m/s (default 0)")
    p.add_argument("--ratio-clip", metavar="C", help="wpm: clip the airflow ratio to ±C (default: no clip)")
    p.add_argument("--lambda", dest="lasso_lambda", metavar="L",
                   help=f"LASSO regularisation λ (default {DEFAULTS['lasso_lambda']})")
    p.add_argument("--gamma", metavar="LO,HI", help="scale the return wind by a factor drawn in [LO, HI], e.g. 0.8,1.2")
    p.add_argument("--wind", metavar="NORTH,EAST", help="fly the return in a constant wind [m/s] (towards north, east)")
    p.add_argument("--draws", metavar="N",
                   help=f"random draws: sensor noise, compass and wind errors (1..2000, default {DEFAULTS['draws']})")
    p.add_argument("--seed", metavar="S", help=f"random seed: the same seed gives the same numbers (default "
                                               f"{DEFAULTS['seed']})")
    p.add_argument("--loss-time", metavar="T", help="flight time [s] at which GNSS is lost (default: the moment "
                                                    "farthest from home)")
    p.add_argument("--set", dest="sets", metavar="FIELD=VALUE", action="append", default=[],
                   help="change any simulator field, e.g. --set kappa=1 --set truth=gnss (the fields: see below)")
    p.add_argument("--json", action="store_true", help="print the result as JSON instead of a table")
    p.add_argument("--bundle", metavar="FILE", type=Path,
                   help="also write the replayable bundle (inputs' sha256, request, results) to FILE, "
                        "for `homewind replay`")


def _loss_sweep_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--loss-sweep", dest="loss_sweep", metavar="N", nargs="?", const="60", default=None,
                   help="lose GNSS at N moments spread over the flight (default 60) instead of one, and report "
                        "each method over every moment")


def register(subparsers) -> None:
    """Add ``rescue``, ``sweep`` and ``evaluate`` to ``subparsers``."""
    epilog = f"{LOSS_EPILOG}\n\n{FIELDS_EPILOG}"
    p = subparsers.add_parser(
        "rescue", help="fly return-home methods after a GNSS loss and report their landing errors",
        description="Lose GNSS on a logged flight and fly every return-home method in the simulator: one row per "
                    "method with the landing error over the random draws.",
        epilog=f"{EXAMPLES['rescue']}\n\n{epilog}")
    _common(p)
    p.add_argument("--method", dest="methods", metavar="ID", nargs="+", action="extend",
                   help=f"methods to fly, one or more of: {' '.join(METHODS)} (default all)")
    p.add_argument("--train", choices=("self", "library"), default=None,
                   help="what LASSO learns from: self = this flight before the loss (default)")
    _loss_sweep_flag(p)
    p.set_defaults(func=run_rescue_cmd)

    p = subparsers.add_parser(
        "sweep", help="wpm α/β sweep: the median landing error for every (α, β)",
        description="The paper's Weighted Proportion Method over a grid of α and β: the median landing error of "
                    "each setting, and the paper's four settings.",
        epilog=f"{EXAMPLES['sweep']}\n\n{epilog}")
    _common(p)
    p.add_argument("--alphas", metavar="LO:HI:STEP", help="α grid (default 0:1:0.05)")
    p.add_argument("--betas", metavar="LO:HI:STEP", help="β grid (default 0:0.5:0.05)")
    p.add_argument("--paper-settings", action="store_true", help="print only the paper's four settings")
    p.set_defaults(func=run_sweep_cmd)

    p = subparsers.add_parser(
        "evaluate", help="every method on several flights, per flight and pooled",
        description="Fly every method home from each flight and pool the results; LASSO learns from the other "
                    "flights (leave-one-flight-out).",
        epilog=f"{EXAMPLES['evaluate']}\n\n{epilog}")
    _common(p, many=True)
    p.add_argument("--method", dest="methods", metavar="ID", nargs="+", action="extend",
                   help=f"methods to fly, one or more of: {' '.join(METHODS)} (default all)")
    p.add_argument("--train", choices=("library", "self"), default=None,
                   help="what LASSO learns from: library = the other flights, leave-one-flight-out (default "
                        f"{EVALUATE_DEFAULTS['lasso_train']}); self = each flight before its loss")
    _loss_sweep_flag(p)
    p.add_argument("--scheduler", metavar="local[:N]|tcp://HOST:PORT", default=None,
                   help="run one task per flight on dask.distributed: a local cluster of N worker processes "
                        "(local = 2) or a running scheduler; the same numbers as without (default: in this process)")
    p.set_defaults(func=run_evaluate_cmd)


def _number(text: str | None, field: str, integer: bool = False):
    if text is None:
        return None
    try:
        return int(text) if integer else float(text)
    except ValueError:
        kind = "an integer" if integer else "a number"
        raise RequestError(f"expected {kind}, got {text!r}", field=field) from None


def _pair(text: str, field: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise RequestError(f"expected two numbers A,B, got {text!r}", field=field)
    return _number(parts[0], field), _number(parts[1], field)


def _value(text: str):
    if text.lower() in ("null", "none"):
        return None
    try:
        return float(text)
    except ValueError:
        return text


def build_request(args: argparse.Namespace) -> dict:
    """The rescue request dict (docs/architecture.md) from the command-line flags."""
    req: dict = {k: v for k, v in (("preset", args.preset), ("sign", args.sign)) if v is not None}
    for key, flag, integer in (("alpha", "--alpha", False), ("beta", "--beta", False), ("draws", "--draws", True),
                               ("seed", "--seed", True), ("loss_time_s", "--loss-time", False),
                               ("epsilon", "--epsilon", False), ("ratio_clip", "--ratio-clip", False),
                               ("lasso_lambda", "--lambda", False)):
        value = _number(getattr(args, key if key != "loss_time_s" else "loss_time"), flag, integer)
        if value is not None:
            req[key] = value
    if getattr(args, "methods", None):
        req["methods"] = args.methods
    if getattr(args, "train", None):
        req["lasso_train"] = args.train
    overrides: dict = {}
    if args.gamma:
        overrides["gamma_lo"], overrides["gamma_hi"] = _pair(args.gamma, "--gamma")
    if args.wind:
        overrides["wind_north"], overrides["wind_east"] = _pair(args.wind, "--wind")
        overrides["wind_source"] = "constant"
    for item in args.sets:
        field, sep, text = item.partition("=")
        if not sep or not field.strip():
            raise RequestError(f"expected FIELD=VALUE, got {item!r}", field="--set")
        overrides[field.strip()] = _value(text.strip())
    if overrides:
        req["overrides"] = overrides
    return req


def split_log_arg(arg: str) -> tuple[str, str | None, str | None]:
    """(log, anemometer or None, mapping or None) of an ``evaluate`` argument ``LOG[+ANEMOMETER][::MAPPING]``.

    The mapping follows the first ``::``. A ``+`` separates the anemometer only when the
    text before ``::`` is not itself an existing file (file names may contain ``+``); the
    last ``+`` is the separator.
    """
    log, sep, mapping = arg.partition("::")
    if sep and not mapping.strip():
        raise RequestError(f"expected LOG::MAPPING with a mapping after '::', got {arg!r}", field="LOG")
    anemometer = None
    if "+" in log and not Path(log).is_file():
        head, _, tail = log.rpartition("+")
        if head and tail:
            log, anemometer = head, tail
    return log, anemometer, (mapping if sep else None)


def _reading_options(args: argparse.Namespace) -> dict:
    """The load options the command's flags give every log (the mapping aside: a log may have its own);
    ``airflow`` and ``utc_offset_h`` are left out at their defaults, so bundles read as before."""
    options = {"clock_offset_s": _number(getattr(args, "clock_offset", "0"), "--clock-offset")}
    if getattr(args, "airflow", "auto") != "auto":
        options["airflow"] = args.airflow
    if getattr(args, "utc_offset", None) is not None:
        options["utc_offset_h"] = _number(args.utc_offset, "--utc-offset")
    return options


def _read_inputs(path: str, args: argparse.Namespace, anemometer: str | None = None,
                 mapping_text: str | None = None) -> tuple[dict, dict, dict, dict]:
    """(file bytes, file names, load options, bundle input record) of one log (and anemometer log)."""
    from homewind.service.bundle import input_record
    from homewind.service.flights import parse_mapping_arg

    mapping_text = args.mapping if mapping_text is None else mapping_text
    mapping = parse_mapping_arg(mapping_text) if mapping_text is not None else None
    log_path = Path(path)
    files = {"log": log_path.read_bytes()}
    names = {"log_name": log_path.name, "anemometer_name": Path(anemometer).name if anemometer else None}
    if anemometer is not None:
        files["anemometer"] = Path(anemometer).read_bytes()
    options = {"mapping": mapping, **_reading_options(args)}
    record = input_record(path, files, {**names, **{k: v for k, v in options.items() if v is not None}})
    return files, names, options, record


def _load(path: str, args: argparse.Namespace, anemometer: str | None = None, mapping_text: str | None = None):
    """(flight, its bundle input record) of one log (and anemometer log) with the command's options."""
    from homewind.service.flights import load_flight

    files, names, options, record = _read_inputs(path, args, anemometer, mapping_text)
    flight = load_flight(files["log"], names["log_name"], anemometer=files.get("anemometer"),
                         anemometer_name=names["anemometer_name"], **options)
    return flight, record


def _write_bundle(args: argparse.Namespace, kind: str, req: dict, out: dict, inputs: list[dict]) -> None:
    """``--bundle FILE``: the replayable bundle of ``out`` (``homewind replay FILE LOG...`` checks it)."""
    if getattr(args, "bundle", None) is None:
        return
    from homewind.service.bundle import make_bundle, replayable

    bundle = replayable(make_bundle(kind, req, out, inputs), out)
    try:
        args.bundle.write_text(json.dumps(bundle, allow_nan=False), encoding="utf-8")
    except OSError as exc:
        raise RequestError(f"cannot write the bundle: {exc.strerror}", field="--bundle") from None


def _what(req: dict, n_flights: int = 1) -> str:
    """What a long run computes, for its progress line."""
    methods = len(req.get("methods") or DEFAULTS["methods"])
    draws = req.get("draws") or DEFAULTS["draws"]
    moments = req.get("instants") or req.get("loss_sweep")
    where = f" × {moments} moments" if moments else ""
    flights = f"{n_flights} flights × " if n_flights > 1 else ""
    return f"flying {flights}{methods} methods{where} × {_draws(draws)}"


def _draws(n: int) -> str:
    return f"{n} draw" if n == 1 else f"{n} draws"


def _f(x, digits: int = 1) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def format_results(results: list[dict], title: str) -> str:
    """One row per method: landing error median / mean / p95 / max [m], success rates, arrival."""
    head = f"{'method':<17} {'median m':>9} {'mean m':>9} {'p95 m':>9} {'max m':>9} {'<=5m':>5} {'<=10m':>5} " \
           f"{'<=20m':>5} {'finished':>8} {'time s':>7}"
    lines = [title, head]
    for r in results:
        e, s = r["landing_error_m"], r["success_rate"]
        pct = lambda v: "n/a" if v is None else f"{100 * v:.0f}%"  # noqa: E731
        lines.append(f"{r['method']:<17} {_f(e['median']):>9} {_f(e['mean']):>9} {_f(e['p95']):>9} "
                     f"{_f(e['max']):>9} {pct(s['5m']):>5} {pct(s['10m']):>5} {pct(s['20m']):>5} "
                     f"{pct(r['finished_rate']):>8} {_f(r.get('return_time_s_median')):>7}")
        if r.get("note"):
            lines.append(f"  note: {r['note']}")
    return "\n".join(lines)


def format_loss_sweep(summary: list[dict], title: str) -> str:
    """One row per method over loss instants: median and p90 of e/D, median error, share within 20 m."""
    lines = [title, f"{'method':<17} {'e/D median':>10} {'e/D p90':>8} {'median m':>9} {'<20m':>5} {'instants':>8}"]
    for r in summary:
        share = r.get("share_within_20m")
        lines.append(f"{r['method']:<17} {_f(r['e_over_d_median'], 3):>10} {_f(r['e_over_d_p90'], 3):>8} "
                     f"{_f(r.get('median_error_m')):>9} {'n/a' if share is None else f'{100 * share:.0f}%':>5} "
                     f"{r.get('instants', ''):>8}")
    return "\n".join(lines)


def _loss_sweep_value(args: argparse.Namespace):
    return _number(args.loss_sweep, "--loss-sweep", integer=True) if args.loss_sweep is not None else None


def run_rescue_cmd(args: argparse.Namespace) -> int:
    """``homewind rescue`` (``--loss-sweep N``: every method from N loss moments)."""
    from homewind.service.rescue import run_loss_sweep, run_rescue

    req = build_request(args)
    n = _loss_sweep_value(args)
    flight, record = _load(args.log, args, args.anemometer)
    if n is not None:
        req["instants"] = n
        with progress.working(_what(req)):
            out = run_loss_sweep(flight, req)
        _write_bundle(args, "loss-sweep", req, out, [record])
        if args.json:
            print(json.dumps(out))
            return 0
        sc, ls = out["scenario"], out["loss_sweep"]
        title = (f"{args.log}: GNSS lost at {len(ls['instants'])} moments farther than {ls['min_distance_m']:g} m "
                 f"from home; preset {sc['preset']}, {_draws(sc['draws'])}, seed {sc['seed']}, "
                 f"wind {sc['wind_source']}")
        print(format_loss_sweep(ls["summary"], title))
        for note in sc["notes"]:
            print(f"note: {note}")
        return 0
    with progress.working(_what(req)):
        out = run_rescue(flight, req)
    _write_bundle(args, "rescue", req, out, [record])
    if args.json:
        print(json.dumps(out))
        return 0
    loss, sc = out["loss"], out["scenario"]
    title = (f"{args.log}: GNSS lost at {loss['time_s']:.1f} s, {loss['distance_m']:.1f} m from home "
             f"(forward drift {loss['forward_drift_m']:.2f} m); preset {sc['preset']}, "
             f"{_draws(sc['draws'])}, seed {sc['seed']}, k {sc['calibration_k']:.3f} (truth {sc['k_true']:.3f})")
    print(format_results(out["results"], title))
    print(f"return wind: {sc['wind_source_reason']}")
    print(f"air speed: u_max {sc['u_max']:.1f} m/s, {sc['u_max_source']}; {sc['vertical_rates_source']}")
    for note in sc["notes"]:
        print(f"note: {note}")
    return 0


def run_sweep_cmd(args: argparse.Namespace) -> int:
    """``homewind sweep``."""
    from homewind.service.rescue import run_sweep

    req = build_request(args)
    req["alphas"], req["betas"] = args.alphas, args.betas
    flight, record = _load(args.log, args, args.anemometer)
    with progress.working("flying wpm over the α/β grid"):
        out = run_sweep(flight, req)
    _write_bundle(args, "sweep", req, out, [record])
    if args.json:
        print(json.dumps(out))
        return 0
    sc = out["scenario"]
    print(f"{args.log}: wpm sweep, preset {sc['preset']}, {_draws(sc['draws'])}, seed {sc['seed']} "
          f"(median landing error [m]; solver {out['solver']})")
    print(f"{'alpha':>6} {'beta':>6} {'median m':>10} {'north m':>10} {'east m':>10}   (the paper's settings)")
    for ps in out["paper_settings"]:
        print(f"{ps['alpha']:>6.2f} {ps['beta']:>6.2f} {_f(ps['median_error_m'], 2):>10} "
              f"{_f(ps['landing_north'], 2):>10} {_f(ps['landing_east'], 2):>10}")
    if not args.paper_settings:
        print("alpha \\ beta " + " ".join(f"{b:>7.2f}" for b in out["betas"]))
        for a, row in zip(out["alphas"], out["median_error_m"], strict=True):
            print(f"{a:>12.2f} " + " ".join(f"{_f(v):>7}" for v in row))
    return 0


def run_evaluate_cmd(args: argparse.Namespace) -> int:
    """``homewind evaluate``."""
    from homewind.service.rescue import run_evaluate

    req = build_request(args)
    n = _loss_sweep_value(args)
    if n is not None:
        req["loss_sweep"] = n
    if args.scheduler is not None:
        out, records = _evaluate_on_cluster(args, req)
        return _print_evaluate(args, req, out, records, n)
    flights, records = [], []
    with progress.steps(len(args.logs), "reading logs", "logs") as bar:
        for arg in args.logs:
            log, anemometer, mapping = split_log_arg(arg)
            flight, record = _load(log, args, anemometer, mapping)
            flights.append((log, flight))
            records.append(record)
            bar.update()
    if n is not None:
        with progress.working(_what(req, len(flights))):
            out = run_evaluate(flights, req)
    else:
        with progress.steps(len(flights), "flying", "flights") as bar:
            out = run_evaluate(flights, req, flown=bar.update)
    return _print_evaluate(args, req, out, records, n)


def _evaluate_on_cluster(args: argparse.Namespace, req: dict) -> tuple[dict, list[dict]]:
    """``evaluate --scheduler``: the workers read the logs (service.fleet); here only the bundle's hashes."""
    from homewind.service.fleet import FlightSpec, evaluate_paths

    options = _reading_options(args)
    specs, records = [], []
    for arg in args.logs:
        log, anemometer, mapping = split_log_arg(arg)
        mapping = args.mapping if mapping is None else mapping
        for path in (log, anemometer):
            if path is not None and not Path(path).is_file():  # before a cluster starts: a typo is instant
                raise FileNotFoundError(2, "No such file or directory", path)
        specs.append(FlightSpec(log, log, anemometer, mapping, **options))
        if args.bundle is not None:  # the workers read the logs; here only their hashes, for the bundle
            records.append(_read_inputs(log, args, anemometer, mapping)[3])
    with progress.steps(len(specs), f"flying on {args.scheduler}", "flights") as bar:
        out = evaluate_paths(specs, req, scheduler=args.scheduler,
                             progress=lambda done, _total: bar.update(done - bar.n))
    return out, records


def _print_evaluate(args: argparse.Namespace, req: dict, out: dict, records: list[dict], n) -> int:
    _write_bundle(args, "evaluate", req, out, records)
    if args.json:
        print(json.dumps(out))
        return 0
    skipped = 0
    for fl in out["flights"]:
        if "error" in fl:  # could not be rescued: skipped, left out of the pooled figures
            skipped += 1
            print(f"{fl['flight']}: skipped: {fl['error']['message']}")
        elif n is not None:
            print(format_loss_sweep(fl["results"], f"{fl['flight']}: {len(fl['instants'])} loss moments"))
        else:
            print(format_results(fl["results"], f"{fl['flight']}: {fl['distance_m']:.1f} m from home at "
                                                f"{fl['loss_time_s']:.1f} s"))
        print()
    used = len(out["flights"]) - skipped
    title = f"pooled over {used} flights" + (f" ({skipped} skipped)" if skipped else "")
    if n is not None:
        print(format_loss_sweep(out["pooled"], title + " × loss moments"))
        return 0
    rows = [{**p, "return_time_s_median": None} for p in out["pooled"]]
    print(format_results(rows, title))
    return 0
