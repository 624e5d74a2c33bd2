"""The real fleet as a benchmark (issue 8): every method from every moment of 42 real flights.

``homewind evaluate`` with a loss sweep over the 42 DJI Matrice 100 flights of the CMU
package-delivery dataset in ``../shared/realdata/cmu-m100-energy`` (FT205 ultrasonic
anemometer read as airflow by the ``cmu-m100`` mapping preset), ``physical`` preset, LASSO
trained leave-one-flight-out on the other flights; then the M600 Pro + TriSonica log alone.
Prints the pooled table per method (median and p90 of e/D over flights × instants, median
landing error, share of instants within 20 m), the CMU figures split by the altitude the
flight was planned at (``parameters.csv``), and the wall time; then the same fleet read with
``airflow="attitude"`` (the wind from the attitude in place of the FT205, both as the drone's
sensor and as the recorded truth: the README's "CMU leg-to-leg wind shift" says why). Not part of the test suite
(it takes about a minute); run by hand or by ``make bench``.

Then the same CMU evaluation on ``dask.distributed`` (``service.fleet``): a LocalCluster of 1 and
of 2 worker processes, timed in the same run (issue 13: ≥ 1.7× with 2 vs 1), checked equal to the
in-process numbers.

Run: ``python bench/bench_fleet.py [--draws N] [--instants N] [--preset physical] [--no-dask]``.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
import time
from pathlib import Path

import numpy as np

from homewind.core.attitude import with_attitude_airflow
from homewind.ingest import read_flight_log
from homewind.service.rescue import run_evaluate

REALDATA = Path(__file__).resolve().parents[1].parent / "shared" / "realdata"
CMU = REALDATA / "cmu-m100-energy"
M600 = REALDATA / "nmt-m600p-trisonica" / "20230419-Flight0_merge.csv"


def table(pooled: list[dict], title: str) -> str:
    lines = [title, f"  {'method':<17} {'e/D median':>10} {'e/D p90':>8} {'median e m':>10} {'<20 m':>6} "
                    f"{'flights':>7} {'instants':>8}"]
    for p in sorted(pooled, key=lambda p: p["e_over_d_median"] if p["e_over_d_median"] is not None else 1e9):
        share = p.get("share_within_20m")
        lines.append(f"  {p['method']:<17} {p['e_over_d_median']:>10.3f} {p['e_over_d_p90']:>8.3f} "
                     f"{p['landing_error_m']['median']:>10.1f} {100 * share:>5.0f}% {p['flights']:>7} "
                     f"{p.get('instants', ''):>8}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=50)
    ap.add_argument("--instants", type=int, default=60)
    ap.add_argument("--preset", default="physical")
    ap.add_argument("--no-dask", action="store_true", help="skip the dask.distributed scaling figures")
    args = ap.parse_args()
    if not CMU.is_dir():
        print(f"{CMU} is absent: nothing to benchmark")
        return 1
    paths = sorted(CMU.glob("flight_*.csv"), key=lambda p: int(re.findall(r"\d+", p.name)[-1]))
    t = time.perf_counter()
    flights = [(p.name, read_flight_log(p, mapping="cmu-m100")) for p in paths]
    t_read = time.perf_counter() - t
    req = {"preset": args.preset, "draws": args.draws, "seed": 0, "loss_sweep": args.instants,
           "lasso_train": "library"}
    t = time.perf_counter()
    out = run_evaluate(flights, req)
    t_eval = time.perf_counter() - t
    fleet_table(out, f"CMU Matrice 100 (FT205 anemometer), {len(flights)} flights", args)
    print(f"  time: read {t_read:.1f} s, evaluate {t_eval:.1f} s (in-process, the kernel on every core)")
    t = time.perf_counter()
    attitude = []
    for name, f in flights:  # what airflow=attitude reads: the same logs, the tilt law's wind for the FT205's
        virtual, reason = with_attitude_airflow(f.without_airflow())
        if reason is None:
            attitude.append((name, virtual))
        else:
            print(f"  {name}: no wind from the attitude: {reason}")
    att = run_evaluate(attitude, req)
    fleet_table(att, f"CMU Matrice 100 read with airflow=attitude (the wind from the attitude), "
                                    f"{len(attitude)} flights", args)
    print(f"  time: {time.perf_counter() - t:.1f} s")
    if not args.no_dask:
        dask_scaling(paths, req, out)
    if M600.is_file():
        m600 = read_flight_log(M600, mapping="nmt-m600p")
        t = time.perf_counter()
        one = run_evaluate([("m600", m600)], {**req, "lasso_train": "self"})
        print(table(one["pooled"], f"M600 Pro + TriSonica, 1 flight, preset {args.preset}, {args.instants} loss "
                                   f"instants x {args.draws} draws (LASSO trained on its own forward phase)"))
        print(f"  time: {time.perf_counter() - t:.1f} s")
    return 0


def fleet_table(out: dict, title: str, args: argparse.Namespace) -> None:
    """The pooled table, the skipped flights and the split by planned altitude of one CMU evaluation."""
    skipped = [f for f in out["flights"] if "error" in f]
    print(table(out["pooled"], f"{title} ({len(skipped)} skipped: {', '.join(f['flight'] for f in skipped) or 'none'}), "
                               f"preset {args.preset}, {args.instants} loss instants x {args.draws} draws"))
    for f in skipped:
        print(f"  skipped {f['flight']}: {f['error']['message']}")
    planned = {int(r["flight"]): r["altitude"] for r in csv.DictReader(open(CMU / "parameters.csv"))}
    by_alt: dict[str, list] = {}
    for f in out["flights"]:
        if "error" in f:
            continue
        fid = int(re.findall(r"\d+", f["flight"])[-1])
        by_alt.setdefault(planned.get(fid, "?"), []).append({r["method"]: r["e_over_d_median"] for r in f["results"]})
    methods = [p["method"] for p in out["pooled"]]
    print("  per planned altitude [m], median over flights of each flight's median e/D:")
    print("  " + f"{'altitude':>12} {'flights':>7} " + " ".join(f"{m[:10]:>10}" for m in methods))
    for alt in sorted(by_alt, key=lambda a: (len(a), a)):
        rows = by_alt[alt]
        print("  " + f"{alt:>12} {len(rows):>7} "
              + " ".join(f"{np.median([r[m] for r in rows]):>10.3f}" for m in methods))


def dask_scaling(paths: list[Path], req: dict, out: dict) -> None:
    """The same evaluation on a LocalCluster of 1 and of 2 worker processes: time, ratio, same numbers."""
    from homewind.service.fleet import FlightSpec, client_for, evaluate_paths

    specs = [FlightSpec(p.name, str(p), mapping="cmu-m100") for p in paths]
    times = {}
    for n in (1, 2):
        client = client_for(f"local:{n}")
        try:
            evaluate_paths(specs[:2], {**req, "loss_sweep": 2, "draws": 2}, client=client)  # warm the workers
            t = time.perf_counter()
            fleet = evaluate_paths(specs, req, client=client)
            times[n] = time.perf_counter() - t
        finally:
            cluster = client.cluster
            client.close()
            cluster.close()
        same = fleet["pooled"] == out["pooled"]
        print(f"  dask LocalCluster of {n} worker process{'es' if n > 1 else ''}: {times[n]:.1f} s "
              f"(same pooled numbers as in-process: {same})")
    print(f"  scaling 2 vs 1 worker: {times[1] / times[2]:.2f}x (goal >= 1.7)")


if __name__ == "__main__":
    sys.exit(main())
