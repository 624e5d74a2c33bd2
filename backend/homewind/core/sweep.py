"""The ``wpm`` α/β sweep (DESIGN §8): median landing error per grid cell over the draws.

Also the paper's four settings (1, 0), (0.95, 0.05), (0.90, 0.10), (0.85, 0.15) with
their landing points, and the line α + β = 1.

Why a linear solve is exact here: with replayed readings the wpm command is
c_k = −v_F,j·(α + s·β·r_k) where guarded samples use factor 1, and every later stage of
the simulator (heading turn, scale, lag, drift v = u + κ·w) is linear and independent
of α and β, until the speed clip. So every landing is S + α·A + β·B per draw, with S, A,
B from three simulator runs at (0, 0), (1, 0), (0, 1). The clip |u| ≤ u_max is convex, so
when no run at the corners of the grid, the paper settings and the line ends clips,
no cell does. Otherwise (sensor readings, or a clip) every cell is simulated, all cells
in one batch on the same draws. Units: metres.
"""

from __future__ import annotations

import numpy as np

from homewind.core import budget
from homewind.core.methods import WeightedProportion
from homewind.core.plan import MethodParams, Prepared
from homewind.core.simulator import horizon, simulate
from homewind.errors import RequestError

PAPER_SETTINGS = ((1.0, 0.0), (0.95, 0.05), (0.90, 0.10), (0.85, 0.15))
MAX_GRID = 2000  # grid cells
ALPHA_GRID = (0.0, 1.0, 0.05)  # the default α values (lo, hi, step): 21
BETA_GRID = (0.0, 0.5, 0.05)  # the default β values: 11
MAX_BATCH = 100_000  # batch elements (cells × draws) per simulator run in the non-linear case


def parse_grid(value: object, field: str, default: tuple[float, float, float]) -> np.ndarray:
    """A grid from a list of numbers, {"lo", "hi", "step"}, "LO:HI:STEP" or None (default). Rounded to 1e-9."""
    if value is None:
        value = default
    if isinstance(value, str):
        try:
            value = tuple(float(x) for x in value.split(":"))
        except ValueError:
            raise RequestError(f"expected LO:HI:STEP, got {value!r}", field=field) from None
        if len(value) != 3:
            raise RequestError("expected LO:HI:STEP", field=field)
    if isinstance(value, dict):
        try:
            value = (float(value["lo"]), float(value["hi"]), float(value["step"]))
        except (KeyError, TypeError, ValueError):
            raise RequestError('expected {"lo", "hi", "step"} numbers', field=field) from None
        return _range(value, field)
    if isinstance(value, tuple):
        return _range(value, field)
    if isinstance(value, list) and value and all(isinstance(v, int | float) and not isinstance(v, bool)
                                                 for v in value):
        grid = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(grid)) or np.any(np.abs(grid) > 10) or grid.size > MAX_GRID:
            raise RequestError("values must be finite, within ±10, at most 2000 of them", field=field)
        return grid
    raise RequestError("expected a list of numbers or {lo, hi, step}", field=field)


def _range(spec: tuple[float, float, float], field: str) -> np.ndarray:
    lo, hi, step = spec
    if not (np.isfinite([lo, hi, step]).all() and step > 0 and hi >= lo and abs(lo) <= 10 and abs(hi) <= 10):
        raise RequestError("need finite LO <= HI within ±10 and STEP > 0", field=field)
    n = int(np.floor((hi - lo) / step + 1e-9)) + 1
    if n > MAX_GRID:
        raise RequestError(f"{n} values; at most {MAX_GRID}", field=field)
    return np.round(lo + step * np.arange(n), 9)


def _landings(prep: Prepared, params: MethodParams, alpha: np.ndarray, beta: np.ndarray,
              draws: int, seed: int, charged: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Landing points (configs, draws, 2) and clip flags (configs,) for (alpha, beta) configs."""
    policy = WeightedProportion(np.repeat(alpha, draws), np.repeat(beta, draws), params.sign,
                                params.epsilon, params.ratio_clip)
    sim = simulate(policy, prep.ctx, draws=draws, seed=seed, repeat=alpha.size, charged=charged)
    return sim.landing.reshape(alpha.size, draws, 2), sim.clipped.reshape(alpha.size, draws).any(axis=1)


def landing_grid(prep: Prepared, params: MethodParams, alpha: np.ndarray, beta: np.ndarray,
                 *, draws: int, seed: int, probes: np.ndarray) -> tuple[np.ndarray, str]:
    """Landing points (configs, draws, 2) [m] for configs (alpha[i], beta[i]); and the solver used.

    ``probes`` (P, 2) are (α, β) points whose convex hull contains every config (the clip check).
    """
    if prep.scenario.reading == "replayed":
        basis = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        extra = [p for p in np.asarray(probes, float) if not any(np.array_equal(p, q) for q in basis)]
        cfg = np.unique(np.vstack([basis, *extra]), axis=0) if extra else basis
        index = [int(np.flatnonzero((cfg == q).all(axis=1))[0]) for q in basis]
        land, clip = _landings(prep, params, cfg[:, 0], cfg[:, 1], draws, seed)
        if not clip.any():
            s = land[index[0]]
            a, b = land[index[1]] - s, land[index[2]] - s
            return s + alpha[:, None, None] * a + beta[:, None, None] * b, "linear"
    per_run = max(1, MAX_BATCH // draws)
    # the whole grid is charged before its first batch flies: refused at once, not after minutes
    budget.charge(alpha.size * draws * horizon(prep.ctx, WeightedProportion.retrace))
    parts = [_landings(prep, params, alpha[i:i + per_run], beta[i:i + per_run], draws, seed, charged=True)[0]
             for i in range(0, alpha.size, per_run)]
    return np.concatenate(parts), "batch"


def sweep_wpm(prep: Prepared, params: MethodParams, alphas: np.ndarray, betas: np.ndarray,
              *, draws: int, seed: int) -> dict:
    """The sweep result dict (architecture: alphas, betas, median_error_m, paper_settings, line)."""
    alphas, betas = np.asarray(alphas, float), np.asarray(betas, float)
    if alphas.size * betas.size > MAX_GRID:
        raise RequestError(f"{alphas.size}×{betas.size} cells; at most {MAX_GRID}", field="alphas")
    ga, gb = np.meshgrid(alphas, betas, indexing="ij")
    paper = np.array(PAPER_SETTINGS)
    line_a = alphas
    cfg_a = np.concatenate([ga.ravel(), paper[:, 0], line_a])
    cfg_b = np.concatenate([gb.ravel(), paper[:, 1], 1.0 - line_a])
    # the clip check needs the corners of the grid and every point outside it (line ends, paper settings)
    corners = np.array([[alphas.min(), betas.min()], [alphas.max(), betas.min()], [alphas.min(), betas.max()],
                        [alphas.max(), betas.max()]])
    others = np.array([[line_a.min(), 1 - line_a.min()], [line_a.max(), 1 - line_a.max()], *paper])
    inside = ((others[:, 0] >= alphas.min()) & (others[:, 0] <= alphas.max()) & (others[:, 1] >= betas.min())
              & (others[:, 1] <= betas.max()))
    hull = np.unique(np.vstack([corners, others[~inside]]), axis=0)
    land, solver = landing_grid(prep, params, cfg_a, cfg_b, draws=draws, seed=seed, probes=hull)
    err = np.median(np.hypot(land[..., 0], land[..., 1]), axis=1)
    n_grid = ga.size
    med_landing = np.median(land, axis=1)
    settings = [{"alpha": float(a), "beta": float(b), "median_error_m": float(err[n_grid + i]),
                 "landing_north": float(med_landing[n_grid + i, 0]),
                 "landing_east": float(med_landing[n_grid + i, 1])}
                for i, (a, b) in enumerate(PAPER_SETTINGS)]
    return {
        "alphas": alphas.tolist(), "betas": betas.tolist(),
        "median_error_m": err[:n_grid].reshape(ga.shape).tolist(),
        "paper_settings": settings,
        "line": {"alpha": line_a.tolist(), "median_error_m": err[n_grid + len(paper):].tolist()},
        "solver": solver,
        "sign": params.sign,
    }
