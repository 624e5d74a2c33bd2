"""Place an anemometer log on a flight's time base (DESIGN §2.2, §3.2).

1. Coarse placement. With absolute clocks on both sides, anemometer time on the flight
   clock is ``t_utc - flight.start_utc + clock_offset_s``. Without one (the flight has no
   ``start_utc`` or the log has no clock) it is ``t_rel + clock_offset_s`` and the lag is
   searched over every placement that overlaps the flight (``aligned_by = "xcorr"``, with a
   warning saying so).
2. Refinement. For candidate lags L the body airflow is rotated to north/east with the
   drone's yaw and resampled onto ``flight.t``; the score is the normalised
   cross-correlation of -a with the ground velocity v (a = w - v, so -a = v - w follows v
   while the wind is steady). The best lag is refined to a fraction of a sample by a
   parabola through the peak. ``lag_s`` is added to the anemometer clock.
3. Resampling. The anemometer's own samples are rotated with the yaw interpolated on the
   circle at their times, then north/east are linearly interpolated onto ``flight.t``
   between *valid* samples at most :data:`MAX_INTERP_GAP_S` apart. No extrapolation:
   outside the anemometer's span the airflow is NaN and invalid.
"""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np

from homewind.core.airflow import body_to_north_east
from homewind.errors import RequestError
from homewind.flight import AirflowMeta, Flight
from homewind.ingest.trisonica import AnemometerLog

# Interpolate only between valid samples at most this far apart [s]: at the sensor's
# usual 5-10 Hz this bridges a few dropped/invalid records, never a real outage.
MAX_INTERP_GAP_S = 1.0
# Without a common clock the search covers every placement overlapping the flight by
# at least this much [s] (or half the shorter series when that is shorter).
MIN_XCORR_OVERLAP_S = 30.0
# Coarse lag step of the wide (no-clock) search [s]; refined at the sample step after.
COARSE_STEP_S = 1.0
# Below this spread of ground speed [m/s] the drone is hovering: -a and v share no
# signal and the cross-correlation cannot place the log; we say so.
MIN_SPEED_STD_MS = 0.3
# A peak score below this is reported as a weak alignment.
WEAK_SCORE = 0.5
# Warn when fewer than this fraction of flight samples get airflow.
SMALL_OVERLAP_FRACTION = 0.5
MIN_SCORE_SAMPLES = 20  # fewer overlapping samples than this give no score
# lags x samples per block of the vectorised lag search (a few arrays of this many floats, ~8 MB each)
LAG_BLOCK_VALUES = 1_000_000


def interp_valid(ts: np.ndarray, ys: np.ndarray, tau: np.ndarray, max_gap_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of ``ys`` (at strictly increasing ``ts`` [s]) at ``tau`` [s].

    Only between neighbours at most ``max_gap_s`` [s] apart; no extrapolation. Returns
    (values, ok) with NaN where not ok. ``ys`` may be 2-D (samples × components).
    """
    n = ts.size
    out_shape = (tau.size,) + ys.shape[1:]
    if n < 2:
        return np.full(out_shape, np.nan), np.zeros(tau.size, dtype=bool)
    i = np.clip(np.searchsorted(ts, tau, side="right") - 1, 0, n - 2)
    t0, t1 = ts[i], ts[i + 1]
    ok = (tau >= ts[0]) & (tau <= ts[-1]) & (t1 - t0 <= max_gap_s)
    frac = np.where(ok, (tau - t0) / (t1 - t0), 0.0)
    if ys.ndim > 1:
        frac = frac[:, None]
    vals = ys[i] + frac * (ys[i + 1] - ys[i])
    vals[~ok] = np.nan
    return vals, ok


class _Aligner:
    """The log's valid samples and the flight's yaw and velocity, ready for many lags.

    Arrays: flight ``t_f`` [s], ``cos_f``/``sin_f`` of yaw, ``vn``/``ve`` [m/s]; anemometer
    ``ts`` [s on the flight clock before the lag], body ``right``/``fwd`` [m/s].
    """

    def __init__(self, t_f, yaw_f, vn, ve, ts, right, fwd, max_gap_s=MAX_INTERP_GAP_S):
        good = np.isfinite(yaw_f)
        psi = np.deg2rad(yaw_f[good])
        self.t_yaw, self.cs_yaw = t_f[good], np.column_stack((np.cos(psi), np.sin(psi)))
        self.t_f, self.yaw_f, self.vn, self.ve = t_f, yaw_f, vn, ve
        self.ts, self.right, self.fwd, self.max_gap_s = ts, right, fwd, max_gap_s
        self.v_ok = np.isfinite(vn) & np.isfinite(ve)

    @classmethod
    def build(cls, flight: Flight, log: AnemometerLog, base: np.ndarray) -> _Aligner:
        keep = log.valid & np.isfinite(base)
        ts, right, fwd = base[keep], log.u[keep], log.v[keep]
        first = np.concatenate(([True], np.diff(ts) > 0))  # duplicate times: keep the first
        return cls(flight.t, flight.yaw, flight.v_north, flight.v_east, ts[first], right[first], fwd[first])

    def decimated(self, period_s: float) -> _Aligner:
        """A copy at about one sample per ``period_s`` [s] on both sides, for the coarse search."""
        sf = max(1, round(period_s / float(np.median(np.diff(self.t_f)))))
        sa = max(1, round(period_s / float(np.median(np.diff(self.ts)))))
        return _Aligner(self.t_f[::sf], self.yaw_f[::sf], self.vn[::sf], self.ve[::sf], self.ts[::sa],
                        self.right[::sa], self.fwd[::sa], self.max_gap_s * sa)

    def yaw_at(self, tau: np.ndarray) -> np.ndarray:
        """Drone yaw [deg] at ``tau`` [s], interpolated on the circle (via cos/sin), NaN outside."""
        # The flight's own gaps are real; yaw across a gap is still the best guess we have.
        vals, ok = interp_valid(self.t_yaw, self.cs_yaw, tau, np.inf)
        yaw = np.rad2deg(np.arctan2(vals[:, 1], vals[:, 0]))
        yaw[~ok] = np.nan
        return yaw

    def airflow(self, lag: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(north, east, ok) on the flight times [m/s] for anemometer times shifted by ``lag`` [s]."""
        t_on_flight = self.ts + lag
        an, ae = body_to_north_east(self.right, self.fwd, self.yaw_at(t_on_flight))
        good = np.isfinite(an) & np.isfinite(ae)
        vals, ok = interp_valid(t_on_flight[good], np.column_stack((an[good], ae[good])), self.t_f,
                                self.max_gap_s)
        return vals[:, 0], vals[:, 1], ok

    def score(self, lag: float) -> tuple[float, int]:
        """Normalised cross-correlation of -a with v at ``lag`` and the samples it used."""
        return self._score_of(*self.airflow(lag))

    def _score_of(self, an: np.ndarray, ae: np.ndarray, ok: np.ndarray) -> tuple[float, int]:
        ok = ok & self.v_ok
        n = int(np.count_nonzero(ok))
        if n < MIN_SCORE_SAMPLES:
            return -np.inf, n
        x = np.concatenate((-an[ok] + an[ok].mean(), -ae[ok] + ae[ok].mean()))
        y = np.concatenate((self.vn[ok] - self.vn[ok].mean(), self.ve[ok] - self.ve[ok].mean()))
        # Elementwise sums, not np.dot: BLAS threads spin on a shared 2-core machine.
        den = np.sqrt(np.sum(x * x) * np.sum(y * y))
        return (float(np.sum(x * y) / den) if den > 0 else 0.0), n

    def scores(self, lags: np.ndarray) -> np.ndarray:
        """:meth:`score` at every lag of ``lags`` (the same numbers), vectorised over blocks of lags.

        The interpolations and the rotation are element-wise, so they run on (lags, samples)
        arrays with the arithmetic of :meth:`airflow`; only the sums over each lag's own
        overlap (whose order fixes the rounding) stay one lag at a time.
        """
        lags = np.asarray(lags, dtype=float)
        out = np.empty(lags.size)
        per_block = max(1, LAG_BLOCK_VALUES // max(self.ts.size, self.t_f.size, 1))
        for b0 in range(0, lags.size, per_block):
            block = lags[b0:b0 + per_block]
            an, ae, ok = self._airflow_block(block)
            for i in range(block.size):
                out[b0 + i] = self._score_of(an[i], ae[i], ok[i])[0]
        return out

    def _airflow_block(self, lags: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`airflow` for a block of lags: (north, east, ok), each (lags, flight samples)."""
        tau = self.ts[None, :] + lags[:, None]
        yaw = self.yaw_at(tau.ravel())  # element-wise: the same numbers as airflow()'s per-lag call
        an, ae = body_to_north_east(self.right, self.fwd, yaw.reshape(tau.shape))
        good = np.isfinite(an) & np.isfinite(ae)
        t_f, n_lags = self.t_f, lags.size
        # airflow() interpolates each lag's valid samples; they are one run of samples (the yaw
        # is NaN only outside the flight), so row i's are columns g0[i]..g1[i]-1
        g0 = np.argmax(good, axis=1)
        g1 = good.shape[1] - np.argmax(good[:, ::-1], axis=1)
        count = good.sum(axis=1)
        run = (count == g1 - g0) & (count >= 2)
        idx = np.zeros((n_lags, t_f.size), dtype=np.intp)
        for i in np.flatnonzero(run):  # interp_valid's bracketing index, row by row
            seg = tau[i, g0[i]:g1[i]]
            idx[i] = g0[i] + np.clip(np.searchsorted(seg, t_f, side="right") - 1, 0, seg.size - 2)
        t0 = np.take_along_axis(tau, idx, axis=1)
        # the rows outside a run keep idx 0; a (decimated) log of one column has no idx + 1 there
        idx1 = np.minimum(idx + 1, tau.shape[1] - 1)
        t1 = np.take_along_axis(tau, idx1, axis=1)
        first = np.take_along_axis(tau, g0[:, None], axis=1)
        last = np.take_along_axis(tau, (g1 - 1)[:, None], axis=1)
        ok = (t_f >= first) & (t_f <= last) & (t1 - t0 <= self.max_gap_s) & run[:, None]
        frac = np.where(ok, (t_f - t0) / (t1 - t0), 0.0)
        out = []
        for comp in (an, ae):
            y0 = np.take_along_axis(comp, idx, axis=1)
            vals = y0 + frac * (np.take_along_axis(comp, idx1, axis=1) - y0)
            vals[~ok] = np.nan
            out.append(vals)
        for i in np.flatnonzero(~run):  # not one run, or under two samples: exactly as airflow() does it
            g = good[i]
            vals_i, ok_i = interp_valid(tau[i][g], np.column_stack((an[i][g], ae[i][g])), t_f, self.max_gap_s)
            out[0][i], out[1][i], ok[i] = vals_i[:, 0], vals_i[:, 1], ok_i
        return out[0], out[1], ok

    def best(self, lags: np.ndarray) -> tuple[float, float]:
        scores = self.scores(lags)
        if not np.isfinite(scores).any():
            return np.nan, -np.inf
        k = int(np.argmax(scores))
        return float(lags[k]), float(scores[k])


def _refine(al: _Aligner, lags: np.ndarray) -> tuple[float, float]:
    """Best lag on the grid ``lags``, then a parabola through the peak and its neighbours."""
    lag, score = al.best(lags)
    if not np.isfinite(lag) or lags.size < 3:
        return lag, score
    step = float(lags[1] - lags[0])
    s_m, s_p = al.score(lag - step)[0], al.score(lag + step)[0]
    if np.isfinite(s_m) and np.isfinite(s_p):
        curv = s_m - 2.0 * score + s_p
        if curv < 0:
            shift = 0.5 * (s_m - s_p) / curv * step
            cand = lag + float(np.clip(shift, -step, step))
            s_c = al.score(cand)[0]
            if s_c >= score:
                return cand, s_c
    return lag, score


def _search(al: _Aligner, lo: float, hi: float, step: float) -> tuple[float, float]:
    """Best lag in [lo, hi] [s]: a coarse grid first (the peak of -a·v is seconds wide), then
    the sample step around the coarse peak, then the parabola (:func:`_refine`)."""
    if hi - lo <= 4 * COARSE_STEP_S:
        return _refine(al, np.arange(lo, hi + step / 2, step) if hi > lo else np.array([lo]))
    lag0, _ = al.decimated(COARSE_STEP_S).best(np.arange(lo, hi + COARSE_STEP_S / 2, COARSE_STEP_S))
    if not np.isfinite(lag0):
        return lag0, -np.inf
    a, b = max(lo, lag0 - 1.5 * COARSE_STEP_S), min(hi, lag0 + 1.5 * COARSE_STEP_S)
    return _refine(al, np.arange(a, b + step / 2, step))


def _utc(epoch_s: float) -> str:
    """A time [s since the epoch] as ``YYYY-MM-DD HH:MM:SS`` UTC, for messages."""
    return datetime.fromtimestamp(epoch_s, UTC).strftime("%Y-%m-%d %H:%M:%S")


def attach_airflow(
    flight: Flight, log: AnemometerLog, *, clock_offset_s: float = 0.0, max_lag_s: float = 30.0
) -> Flight:
    """Attach the anemometer airflow to ``flight``: rotate, align, resample (module docstring).

    ``clock_offset_s`` [s] is added to the anemometer clock before anything else (+3.4
    when the logger's clock runs 3.4 s behind the drone's; a logger zone is better given
    to the parser as ``naive_tz``, which the CLI and the API do not expose); ``max_lag_s`` [s] bounds the cross-correlation
    refinement around it when both clocks are absolute. Returns ``flight.replace(airflow_north=,
    airflow_east=, airflow_valid=, airflow_meta=)`` [m/s] plus warnings. Raises
    :class:`RequestError` when the log cannot overlap the flight.
    """
    if not (np.isfinite(clock_offset_s) and np.isfinite(max_lag_s) and max_lag_s >= 0):
        raise RequestError("clock_offset_s and max_lag_s must be finite, max_lag_s >= 0", field="max_lag_s")
    if flight.samples < 2:
        raise RequestError("need at least two flight samples to attach an anemometer log", field="anemometer")
    if log.samples_valid < MIN_SCORE_SAMPLES:
        # fewer than this can never overlap the flight on enough samples to be scored, hence placed
        raise RequestError(f"{log.source}: {log.samples_valid} valid anemometer sample(s); at least "
                           f"{MIN_SCORE_SAMPLES} are needed to place the log on the flight (a few seconds of "
                           "recording)", field="anemometer")
    warnings: list[str] = []
    by_time = flight.start_utc is not None and log.has_clock
    if by_time:
        start = flight.start_utc if flight.start_utc.tzinfo else flight.start_utc.replace(tzinfo=UTC)
        base = log.t_utc - start.timestamp() + clock_offset_s
    else:
        base = log.t_rel + clock_offset_s
    if np.count_nonzero(np.isfinite(flight.yaw)) < 2:
        raise RequestError("the flight log has no yaw: the airflow cannot be rotated to north/east",
                           field="anemometer")
    al = _Aligner.build(flight, log, base)
    if al.ts.size < 2:
        raise RequestError("no valid anemometer sample with a usable time", field="anemometer")
    step = float(np.median(np.diff(al.ts)))
    step = min(step, float(np.median(np.diff(flight.t)))) if step > 0 else float(np.median(np.diff(flight.t)))
    moving = float(np.nanstd(np.hypot(flight.v_north, flight.v_east))) >= MIN_SPEED_STD_MS
    if by_time:
        lag, score = _search(al, -max_lag_s, max_lag_s, step)
        overlap = min(flight.t[-1], al.ts[-1]) - max(flight.t[0], al.ts[0])  # [s] at lag 0
        if not np.isfinite(lag) and overlap > 0:
            raise RequestError(
                f"the anemometer log overlaps the flight on only {overlap:.1f} s ({log.samples_valid} valid samples): "
                "too little to align it; give a log recorded over more of the flight", field="anemometer")
        if not np.isfinite(lag):
            raise RequestError(
                f"the anemometer log does not overlap the flight within ±{max_lag_s:g} s of the absolute clocks "
                f"(the flight runs {_utc(start.timestamp() + flight.t[0])} to {_utc(start.timestamp() + flight.t[-1])}"
                f" UTC, the anemometer log {_utc(start.timestamp() + al.ts[0])} to "
                f"{_utc(start.timestamp() + al.ts[-1])} UTC after the clock offset): check clock_offset_s "
                "(a logger clock without a zone is read as UTC)", field="clock_offset_s")
        if not moving:
            lag, score = 0.0, al.score(0.0)[0]
            warnings.append("airflow: the drone barely moves, so the lag was not refined by cross-correlation;"
                            " placed by the absolute clocks alone")
    else:
        span_f, span_a = flight.t[-1] - flight.t[0], al.ts[-1] - al.ts[0]
        need = min(MIN_XCORR_OVERLAP_S, 0.5 * min(span_f, span_a))
        lo, hi = flight.t[0] - al.ts[-1] + need, flight.t[-1] - al.ts[0] - need
        lag, score = _search(al, lo, hi, step) if hi > lo else _search(al, 0.5 * (lo + hi), 0.5 * (lo + hi), step)
        if not np.isfinite(lag):
            raise RequestError("the anemometer log cannot be placed on the flight (too short?)", field="anemometer")
        why = "the flight log has no absolute start time" if flight.start_utc is None else \
            "the anemometer log has no clock"
        warnings.append(f"airflow: {why}; aligned by cross-correlation alone over the whole flight "
                        f"(lag {lag:.2f} s, score {score:.2f})" + ("" if moving else
                        "; the drone barely moves, so this placement is unreliable"))
    if moving and score < WEAK_SCORE:
        warnings.append(f"airflow: weak alignment (cross-correlation {score:.2f} at lag {lag:.2f} s): "
                        "check the anemometer's orientation (orientuv) and clock")
    score = score if np.isfinite(score) else float("nan")
    north, east, ok = al.airflow(lag)
    frac = float(np.count_nonzero(ok)) / flight.samples
    if frac < SMALL_OVERLAP_FRACTION:
        warnings.append(f"airflow: the anemometer covers only {100 * frac:.0f}% of the flight samples")
    if log.samples_invalid:
        warnings.append(f"airflow: {log.samples_invalid} invalid anemometer record(s) ignored")
    if log.fields_ignored:  # a data logger's extra words: say what was used, what was not
        warnings.append(f"airflow: anemometer fields read: {', '.join(log.fields_read)} (wind from U and V); "
                        f"ignored: {', '.join(log.fields_ignored)}")
    meta = AirflowMeta(
        source=log.source, samples_valid=log.samples_valid, samples_invalid=log.samples_invalid,
        lag_s=float(lag), lag_score=float(score), clock_offset_s=float(clock_offset_s),
        orientuv=log.orientuv, aligned_by="time" if by_time else "xcorr",
    )
    out = flight.replace(airflow_north=north, airflow_east=east, airflow_valid=ok, airflow_meta=meta)
    for w in warnings:
        out = out.with_warning(w)
    return out
