"""``homewind rescue`` as a whole process: start-up included, what a shell user waits for.

    .venv/bin/python bench/bench_cli.py [--runs 7]

Times, each the median of ``--runs`` runs taken in turn (A B C A B C ...: pairing keeps the
ratios meaningful when the machine's speed drifts):

* A: ``homewind rescue samples/survey/flight.csv --anemometer ... --preset paper --draws 1`` (issue 13's
  case: small enough for the interpreted kernel, so numba is never imported);
* B: the same at the default request (``physical``, 100 draws: the compiled kernel, loaded from
  numba's on-disk cache);
* C: the floor, ``python -c "import numpy, pandas"`` (the imports any run of the CLI needs);

and prints A/C and B/C. The goal for A is 1.0 s.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).parent / "homewind"
SURVEY = ["samples/survey/flight.csv", "--anemometer", "samples/survey/anemometer.txt"]
GOAL_S = 1.0


def run(cmd: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args(argv)
    cases = {
        "A rescue, paper, 1 draw": [str(EXE), "rescue", *SURVEY, "--preset", "paper", "--draws", "1"],
        "B rescue, default (physical, 100 draws)": [str(EXE), "rescue", *SURVEY],
        "C floor: python -c 'import numpy, pandas'": [sys.executable, "-c", "import numpy, pandas"],
    }
    for cmd in cases.values():  # warm the file cache and numba's on-disk cache
        run(cmd)
    times: dict[str, list[float]] = {k: [] for k in cases}
    for _ in range(args.runs):
        for name, cmd in cases.items():
            times[name].append(run(cmd))
    med = {k: statistics.median(v) for k, v in times.items()}
    floor = med["C floor: python -c 'import numpy, pandas'"]
    print(f"whole process, median of {args.runs} (min-max):")
    for name, v in times.items():
        print(f"  {name:44} {med[name]:.3f} s ({min(v):.3f}-{max(v):.3f})  {med[name] / floor:.2f}x the floor")
    a = med["A rescue, paper, 1 draw"]
    print(f"goal A <= {GOAL_S:.1f} s: {'met' if a <= GOAL_S else 'NOT met'} ({a:.2f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
