"""Is the CMU FT205's leg-to-leg wind shift a body-frame airflow bias? (issue 8, item b)

The 42 DJI Matrice 100 flights of ``../shared/realdata/cmu-m100-energy`` (``cmu-m100`` mapping).
The hypothesis tested: the anemometer reading carries an airflow b fixed in the body frame
(mounting, propwash, boom interference) that turns with the yaw, so w = v + k·a carries
k·R(ψ)·b, which a real wind would not. The M100 flies its legs sideways (yaw − course is 90–95°
on every steady leg, IQR ±2°), so on a leg the body frame is tied to the track.

1. Steady legs: |v| > 2 m/s, |v_up| < 0.7 m/s, above 5 m, course within 12° of the leg's mean,
   1.5 s trimmed at both ends, at least 6 s, within 10 m of the flight's median leg height; the
   flights with at least 3 such legs. Per leg the mean wind v + k·a (k the whole-log
   ``checks.calibration_k``) and the mean heading. Per flight, b (complex: body forward + i·right)
   by least squares in w_leg = w0 + k·e^{iψ}·b, weights = leg duration: the share of the
   leg-to-leg variance it explains, against the share 2 free parameters explain by chance with n
   legs (1/(n − 1)). Then one b for the whole fleet (an installation property), fitted with a
   wind per flight, scored leave-one-flight-out on the held-out flight's legs.
2. The same fit on the slow level samples at altitude (|v| < 1 m/s, |v_up| < 0.3 m/s, 10 s
   windows, demeaned per window: where the yaw turns without the track), split per flight into
   first and second half (fit on the first, score on the second).
3. An independent reference: the wind from the attitude (``core.attitude``: the tilt law fitted
   on GNSS alone, the anemometer ignored), per leg; the direction of the anemometer airflow
   against the attitude air velocity per heading; a rotation of the airflow by a function of the
   heading δ(ψ) = c0 + c1·cos ψ + c2·sin ψ (the shape of a compass deviation) fitted against it,
   scored on the anemometer's own leg-to-leg shift leave-one-flight-out and on a split in time.
4. The wind change after a loss instant (mean of the next 40 s against the 30 s estimate at t0,
   every 5 s of cruise) and between consecutive flights of the same day (≤ 60 min apart), for the
   anemometer and for the attitude.
5. When the wind moves: on a 1 s grid above 15 m, the change of the mean wind from the 10 s
   before to the 10 s after a moment (5 s either side skipped), across a turn (the yaw turns more
   than 60° in 10 s) and at a constant heading (under 20° in every 10 s of the 30 s), the latter
   split by the largest vertical speed in the 30 s: level (≤ 0.5 m/s) or climbing/descending
   (> 1.5 m/s). A real wind knows neither the drone's turns nor its climbs.

Not part of the test suite (about a minute); run: ``python bench/bench_cmu_heading.py``.
"""

from __future__ import annotations

import csv
import datetime as dt
import re
import sys
from pathlib import Path

import numpy as np

from homewind.core import checks
from homewind.core.attitude import with_attitude_airflow
from homewind.ingest import read_flight_log

CMU = Path(__file__).resolve().parents[1].parent / "shared" / "realdata" / "cmu-m100-energy"
LEG_MIN_S, LEG_TRIM_S, LEG_TURN_DEG, LEG_HEIGHT_BAND_M = 6.0, 1.5, 12.0, 10.0
MIN_LEGS = 3
ATT_MIN_AIR_MS = 4.0  # the attitude's air-velocity direction is not trusted below this air speed
SPLIT_DATE = dt.datetime(2019, 7, 10)  # time split of the heading rotation: fit before, score after


def load() -> list[dict]:
    """Every CMU flight as complex arrays (north + i·east) on its samples with valid airflow."""
    meta = {int(r["flight"]): r for r in csv.DictReader(open(CMU / "parameters.csv"))}
    out = []
    for p in sorted(CMU.glob("flight_*.csv"), key=lambda p: int(re.findall(r"\d+", p.name)[-1])):
        fid = int(re.findall(r"\d+", p.name)[-1])
        f = read_flight_log(p, mapping="cmu-m100")
        bare = f.without_airflow()
        virtual, reason = with_attitude_airflow(bare)
        ok = f.airflow_valid & np.isfinite(f.airflow_north) & np.isfinite(f.airflow_east)
        v = f.v_north + 1j * f.v_east
        a_att = (virtual.airflow_north + 1j * virtual.airflow_east) if reason is None else np.full(f.samples, np.nan)
        r = meta[fid]
        out.append({
            "id": fid, "k": checks.calibration_k(f), "t": f.t[ok], "v": v[ok], "v_up": f.v_up[ok],
            "h": f.height[ok], "a": (f.airflow_north + 1j * f.airflow_east)[ok],
            "hd": np.exp(1j * np.radians(f.yaw[ok])), "w_att": (v + a_att)[ok],
            "when": dt.datetime.fromisoformat(f"{r['date']} {int(r['local_time'].split(':')[0]):02d}:"
                                              f"{r['local_time'].split(':')[1]}"),
            "alt": r["altitude"], "speed": float(r["speed"]),
        })
    return out


def legs(fl: dict) -> list[np.ndarray]:
    """Index arrays of the steady legs at the flight's cruise height (module docstring)."""
    v, t = fl["v"], fl["t"]
    moving = (np.abs(v) > checks.MOVING_SPEED_MS) & (np.abs(fl["v_up"]) < 0.7) & (fl["h"] > 5.0)
    edges = np.flatnonzero(np.diff(np.concatenate(([0], moving.astype(int), [0]))))
    found = []
    for s, e in zip(edges[::2], edges[1::2], strict=True):
        i = s
        while i < e:
            j, ref = i, v[i] / abs(v[i])
            while j < e and abs(np.angle(v[j] / abs(v[j]) / ref)) < np.radians(LEG_TURN_DEG):
                j += 1
                ref = np.mean(v[i:j] / np.abs(v[i:j]))
                ref /= abs(ref)
            sel = np.arange(i, j)
            sel = sel[(t[sel] >= t[sel[0]] + LEG_TRIM_S) & (t[sel] <= t[sel[-1]] - LEG_TRIM_S)]
            if sel.size and t[sel[-1]] - t[sel[0]] >= LEG_MIN_S:
                found.append(sel)
            i = max(j, i + 1)
    if not found:
        return []
    h = np.array([fl["h"][s].mean() for s in found])
    return [s for s, hh in zip(found, h, strict=True) if abs(hh - np.median(h)) < LEG_HEIGHT_BAND_M]


def leg_table(fl: dict, a: np.ndarray, k: float) -> dict:
    """Per leg: mean anemometer wind, attitude wind, airflow, ground velocity, heading, duration."""
    sel = fl["legs"]
    mean = lambda x: np.array([np.nanmean(x[s]) for s in sel])  # noqa: E731
    hd = mean(fl["hd"])
    return {"w": mean(fl["v"] + k * a), "w_att": mean(fl["w_att"]), "a": mean(a), "v": mean(fl["v"]),
            "hd": hd / np.abs(hd), "wt": np.array([fl["t"][s[-1]] - fl["t"][s[0]] for s in sel])}


def demean(x: np.ndarray, wt: np.ndarray) -> np.ndarray:
    return x - np.average(x, weights=wt)


def spread(w: np.ndarray, wt: np.ndarray) -> float:
    """Duration-weighted mean squared deviation of the leg winds from their mean [m²/s²]."""
    return float(np.average(np.abs(demean(w, wt)) ** 2, weights=wt))


def complex_ls(pairs: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> complex:
    """b minimising Σ wt·|y − b·x|² over (y, x, wt) (y, x demeaned already)."""
    num = sum(np.sum(wt * np.conj(x) * y) for y, x, wt in pairs)
    den = sum(np.sum(wt * np.abs(x) ** 2) for y, x, wt in pairs)
    return complex(num / den) if den > 0 else 0j


def bias_design(fl: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lt = fl["table"]
    return demean(lt["w"], lt["wt"]), demean(fl["k"] * lt["hd"], lt["wt"]), lt["wt"]


def slow_design(fl: dict, part: np.ndarray | None = None, window_s: float = 10.0):
    """Slow level samples at altitude, demeaned per window: (y, x, weights) of the body-bias fit."""
    m = (fl["h"] > 5.0) & (np.abs(fl["v"]) < 1.0) & (np.abs(fl["v_up"]) < 0.3)
    if part is not None:
        m &= part
    w, x, win = fl["v"][m] + fl["k"] * fl["a"][m], fl["k"] * fl["hd"][m], np.floor(fl["t"][m] / window_s)
    ys, xs = [], []
    for u in np.unique(win):
        s = win == u
        if s.sum() >= 5:
            ys.append(w[s] - w[s].mean())
            xs.append(x[s] - x[s].mean())
    if not ys:
        return np.zeros(0, complex), np.zeros(0, complex), np.zeros(0)
    y, x = np.concatenate(ys), np.concatenate(xs)
    return y, x, np.ones(y.size)


def deviation(c: np.ndarray, psi: np.ndarray) -> np.ndarray:
    return c[0] + c[1] * np.cos(psi) + c[2] * np.sin(psi)


def fit_deviation(rows: np.ndarray) -> np.ndarray:
    """δ(ψ) [rad] by weighted least squares on rows of (flight, δ, ψ, weight)."""
    d, p, w = rows[:, 1], rows[:, 2], np.sqrt(rows[:, 3])
    x = np.column_stack([np.ones_like(p), np.cos(p), np.sin(p)])
    return np.linalg.lstsq(x * w[:, None], d * w, rcond=None)[0]


def rotated_spread(fl: dict, c: np.ndarray) -> float:
    a = fl["a"] * np.exp(-1j * deviation(c, np.angle(fl["hd"])))
    k = _k(fl["v"], a)
    lt = leg_table(fl, a, k)
    return spread(lt["w"], lt["wt"])


def _k(v: np.ndarray, a: np.ndarray) -> float:
    """checks.calibration_k's closed form on complex arrays."""
    vc, ac = v - v.mean(), a - a.mean()
    cov = float(np.sum((np.conj(vc) * ac).real))
    return float(np.clip(-np.sum(np.abs(vc) ** 2) / cov, checks.K_MIN, checks.K_MAX)) if cov < 0 else checks.K_DEFAULT


def main() -> int:
    if not CMU.is_dir():
        print(f"{CMU} is absent: nothing to measure")
        return 1
    fleet = [fl for fl in load() if np.abs(fl["v"]).max() > checks.MOVING_SPEED_MS]
    for fl in fleet:
        fl["legs"] = legs(fl)
        fl["table"] = leg_table(fl, fl["a"], fl["k"])
    rel = np.array([np.angle(fl["hd"][s].mean() / fl["v"][s].mean(), deg=True) for fl in fleet for s in fl["legs"]])
    print(f"{len(fleet)} moving flights; on the steady legs yaw − course is {np.median(rel):.0f}° "
          f"(IQR {np.percentile(rel, 25):.0f}…{np.percentile(rel, 75):.0f}): the M100 flies sideways")
    used = [fl for fl in fleet if len(fl["legs"]) >= MIN_LEGS]
    print(f"\n1. body bias from the legs ({len(used)} flights with >= {MIN_LEGS} steady legs)")
    print(f"  {'flight':>6} {'alt':>4} {'speed':>5} {'k':>5} {'legs':>4} {'shift rms':>9} {'attitude':>8} "
          f"{'b_fwd':>6} {'b_right':>7} {'explained':>9} {'chance':>6}")
    bs, explained, chance = [], [], []
    for fl in used:
        y, x, wt = bias_design(fl)
        b = complex_ls([(y, x, wt)])
        lt = fl["table"]
        s0, s1 = spread(lt["w"], wt), float(np.average(np.abs(y - b * x) ** 2, weights=wt))
        bs.append(b)
        explained.append(1 - s1 / s0)
        chance.append(1 / (len(wt) - 1))
        print(f"  {fl['id']:>6} {fl['alt']:>4} {fl['speed']:>5.0f} {fl['k']:>5.2f} {len(wt):>4} {np.sqrt(s0):>9.2f} "
              f"{np.sqrt(spread(lt['w_att'], wt)):>8.2f} {b.real:>6.2f} {b.imag:>7.2f} {explained[-1]:>9.2f} "
              f"{chance[-1]:>6.2f}")
    bs = np.array(bs)
    print(f"  per-flight b [m/s]: forward median {np.median(bs.real):.2f} (IQR {np.percentile(bs.real, 25):.2f}…"
          f"{np.percentile(bs.real, 75):.2f}, negative in {np.sum(bs.real < 0)}/{bs.size}), right median "
          f"{np.median(bs.imag):.2f} (IQR {np.percentile(bs.imag, 25):.2f}…{np.percentile(bs.imag, 75):.2f}); "
          f"explained median {np.median(explained):.2f} against {np.median(chance):.2f} by chance")
    pooled = complex_ls([bias_design(fl) for fl in used])
    tot0 = tot1 = 0.0
    better = 0
    for fl in used:
        b = complex_ls([bias_design(g) for g in used if g is not fl])
        y, x, wt = bias_design(fl)
        v0, v1 = float(np.sum(wt * np.abs(y) ** 2)), float(np.sum(wt * np.abs(y - b * x) ** 2))
        tot0, tot1, better = tot0 + v0, tot1 + v1, better + (v1 < v0)
    print(f"  one b for the fleet: ({pooled.real:.2f} forward, {pooled.imag:.2f} right) m/s; leave-one-flight-out "
          f"the held-out legs' variance × {tot1 / tot0:.2f} (better in {better}/{len(used)})")

    print("\n2. body bias from the slow level samples at altitude (yaw turning, track not)")
    slow = [fl for fl in fleet if slow_design(fl)[0].size]
    b_slow = complex_ls([slow_design(fl) for fl in slow])
    per = np.array([complex_ls([slow_design(fl)]) for fl in slow])
    print(f"  {len(slow)} flights: pooled b ({b_slow.real:.2f}, {b_slow.imag:.2f}) m/s; per flight forward < 0 in "
          f"{np.sum(per.real < 0)}/{per.size}, right > 0 in {np.sum(per.imag > 0)}/{per.size}")
    h0 = h1 = 0.0
    better = n = 0
    for fl in slow:
        first = fl["t"] < fl["t"][-1] / 2
        b1 = complex_ls([slow_design(fl, first)])
        y, x, _ = slow_design(fl, ~first)
        if y.size == 0:
            continue
        v0, v1 = float(np.sum(np.abs(y) ** 2)), float(np.sum(np.abs(y - b1 * x) ** 2))
        h0, h1, better, n = h0 + v0, h1 + v1, better + (v1 < v0), n + 1
    print(f"  fitted on each flight's first half, scored on its second: variance × {h1 / h0:.2f} "
          f"(better in {better}/{n})")
    t0 = t1 = 0.0
    for fl in used:
        a = fl["a"] - fl["hd"] * b_slow
        lt = leg_table(fl, a, _k(fl["v"], a))
        t0 += spread(fl["table"]["w"], fl["table"]["wt"])
        t1 += spread(lt["w"], lt["wt"])
    print(f"  that b applied to the legs of section 1 (k refitted): leg-to-leg rms {np.sqrt(t0 / len(used)):.2f} -> "
          f"{np.sqrt(t1 / len(used)):.2f} m/s")

    print("\n3. against the wind from the attitude (tilt law fitted on GNSS alone)")
    dev_w = np.concatenate([demean(fl["table"]["w"], fl["table"]["wt"]) / fl["table"]["hd"] for fl in used])
    dev_a = np.concatenate([demean(fl["table"]["w_att"], fl["table"]["wt"]) / fl["table"]["hd"] for fl in used])
    wts = np.concatenate([fl["table"]["wt"] for fl in used])
    rms = lambda x: float(np.sqrt(np.average(x ** 2, weights=wts)))  # noqa: E731
    print(f"  leg deviation from the flight's mean, in the leg's body frame [m/s rms]: anemometer forward (cross-track) "
          f"{rms(dev_w.real):.2f}, right (along-track) {rms(dev_w.imag):.2f}; attitude {rms(dev_a.real):.2f}, "
          f"{rms(dev_a.imag):.2f}")
    rows = []
    for fl in used:
        lt = fl["table"]
        a_att = lt["w_att"] - lt["v"]
        for i in range(len(lt["wt"])):
            if np.isfinite(a_att[i]) and abs(a_att[i]) >= ATT_MIN_AIR_MS:
                rows.append((fl["id"], np.angle(fl["k"] * lt["a"][i] / a_att[i]), np.angle(lt["hd"][i]), lt["wt"][i]))
    rows = np.array(rows)
    psi = np.degrees(rows[:, 2]) % 360
    print(f"  direction of the anemometer airflow − the attitude air velocity, per heading ({len(rows)} legs, "
          f"attitude air speed >= {ATT_MIN_AIR_MS:g} m/s):")
    for lo in range(0, 360, 45):
        m = (psi >= lo) & (psi < lo + 45)
        if m.any():
            d = np.degrees(rows[m, 1])
            print(f"    heading {lo:>3}–{lo + 45:<3}° {m.sum():>3} legs: {np.median(d):6.1f}° "
                  f"(IQR {np.percentile(d, 25):6.1f}…{np.percentile(d, 75):6.1f})")
    c = fit_deviation(rows)
    print(f"  δ(ψ) = {np.degrees(c[0]):.1f}° + {np.degrees(c[1]):.1f}°·cos ψ + {np.degrees(c[2]):.1f}°·sin ψ "
          "(all flights); the anemometer's own leg-to-leg rms with the airflow turned by −δ(ψ):")
    base = sum(spread(fl["table"]["w"], fl["table"]["wt"]) for fl in used)
    lofo = [rotated_spread(fl, fit_deviation(rows[rows[:, 0] != fl["id"]])) for fl in used]
    better = sum(x < spread(fl["table"]["w"], fl["table"]["wt"]) for x, fl in zip(lofo, used, strict=True))
    print(f"    leave-one-flight-out: {np.sqrt(base / len(used)):.2f} -> {np.sqrt(sum(lofo) / len(used)):.2f} m/s "
          f"(better in {better}/{len(used)})")
    early = {fl["id"] for fl in used if fl["when"] < SPLIT_DATE}
    c_early = fit_deviation(rows[np.isin(rows[:, 0], list(early))])
    c_late = fit_deviation(rows[~np.isin(rows[:, 0], list(early))])
    late = [fl for fl in used if fl["id"] not in early]
    b0 = sum(spread(fl["table"]["w"], fl["table"]["wt"]) for fl in late)
    sc = [rotated_spread(fl, c_early) for fl in late]
    better = sum(x < spread(fl["table"]["w"], fl["table"]["wt"]) for x, fl in zip(sc, late, strict=True))
    print(f"    fitted before {SPLIT_DATE:%Y-%m-%d} ({len(early)} flights), scored after ({len(late)}): "
          f"{np.sqrt(b0 / len(late)):.2f} -> {np.sqrt(sum(sc) / len(late)):.2f} m/s (better in {better}/{len(late)}); "
          f"coefficients early {np.round(np.degrees(c_early), 1).tolist()}°, late {np.round(np.degrees(c_late), 1).tolist()}°")

    print("\n4. how much the wind moves: anemometer against attitude")
    ch = {"anemometer": [], "attitude": []}
    for fl in fleet:
        t = fl["t"]
        good = np.isfinite(fl["w_att"]) & (fl["h"] > 5.0)
        cruise = np.flatnonzero(good & (np.abs(fl["v"]) > checks.MOVING_SPEED_MS))
        if cruise.size < 50:
            continue
        for t0 in np.arange(t[cruise[0]] + 30.0, t[cruise[-1]] - 40.0, 5.0):
            past, fut = good & (t <= t0) & (t > t0 - 30.0), good & (t > t0) & (t <= t0 + 40.0)
            if past.sum() < 20 or fut.sum() < 30:
                continue
            wgt = np.exp(-(t0 - t[past]) / 30.0)
            for name, w in (("anemometer", fl["v"] + fl["k"] * fl["a"]), ("attitude", fl["w_att"])):
                ch[name].append(abs(w[fut].mean() - np.average(w[past], weights=wgt)))
    for name, x in ch.items():
        print(f"  {name:>10}: |mean wind of the next 40 s − the 30 s estimate at t0| median {np.median(x):.2f}, "
              f"p90 {np.percentile(x, 90):.2f} m/s ({len(x)} instants)")
    means = {}
    for fl in fleet:
        m = np.isfinite(fl["w_att"]) & (fl["h"] > 5.0) & (np.abs(fl["v"]) > checks.MOVING_SPEED_MS)
        if m.sum() >= 50:
            means[fl["id"]] = (fl["when"], np.mean(fl["v"][m] + fl["k"] * fl["a"][m]), np.mean(fl["w_att"][m]))
    order = sorted(means, key=lambda i: means[i][0])
    pairs = [(abs(means[a][1] - means[b][1]), abs(means[a][2] - means[b][2])) for a, b in zip(order, order[1:], strict=False)
             if 0 < (means[b][0] - means[a][0]).total_seconds() <= 3600]
    pairs = np.array(pairs)
    print(f"  consecutive flights of the same day (<= 60 min apart, {len(pairs)} pairs): |Δ mean wind| median "
          f"anemometer {np.median(pairs[:, 0]):.2f}, attitude {np.median(pairs[:, 1]):.2f} m/s")
    jumps()
    return 0


TURN_DEG, STEADY_DEG = 60.0, 20.0  # [deg in 10 s] a turn; a constant heading
LEVEL_MS, VERTICAL_MS = 0.5, 1.5  # [m/s] largest |v_up| over the 30 s: level / climbing or descending
JUMP_MIN_HEIGHT_M = 15.0  # [m] above the ground effect and the take-off


def _grid_wind(fl, grid: np.ndarray, k: float) -> np.ndarray:
    """v + k·a of ``fl`` on ``grid`` [s] (north + i·east, m/s), interpolated over its valid airflow."""
    ok = fl.airflow_valid
    return (np.interp(grid, fl.t[ok], fl.v_north[ok] + k * fl.airflow_north[ok])
            + 1j * np.interp(grid, fl.t[ok], fl.v_east[ok] + k * fl.airflow_east[ok]))


def _jump(w: np.ndarray, c: int) -> float:
    """|mean of w over [c + 5, c + 15) − its mean over [c − 15, c − 5)| on a 1 s grid."""
    return abs(w[c + 5:c + 15].mean() - w[c - 15:c - 5].mean())


def jumps() -> None:
    """Section 5 of the module docstring (read with ``airflow="attitude"`` beside the anemometer)."""
    from homewind.service.flights import load_flight_files

    print("\n5. when the wind moves: |Δ mean wind| from the 10 s before to the 10 s after a moment [m/s]")
    rows = {"turn": [], "level": [], "vertical": []}
    for p in sorted(CMU.glob("flight_*.csv"), key=lambda p: int(re.findall(r"\d+", p.name)[-1])):
        f = read_flight_log(p, mapping="cmu-m100")
        if not f.has_attitude:
            continue
        g = load_flight_files(p, mapping="cmu-m100", airflow="attitude")
        grid = np.arange(f.t[0], f.t[-1], 1.0)
        w_ane, w_att = _grid_wind(f, grid, checks.calibration_k(f)), _grid_wind(g, grid, 1.0)
        h = np.interp(grid, f.t, f.height)
        up = np.abs(np.interp(grid, f.t, f.v_up))
        yaw = np.degrees(np.interp(grid, f.t, np.unwrap(np.radians(f.yaw))))
        turn10 = np.abs(yaw[10:] - yaw[:-10])  # turn10[i]: how far the yaw turned over [i, i + 10] s
        c = 15
        while c < grid.size - 15:
            if h[c] > JUMP_MIN_HEIGHT_M and turn10[c - 5] > TURN_DEG:
                rows["turn"].append((_jump(w_ane, c), _jump(w_att, c)))
                c += 30  # one moment per turn
            else:
                c += 1
        for c in range(15, grid.size - 15, 5):
            if h[c] <= JUMP_MIN_HEIGHT_M or max(turn10[c - 15], turn10[c - 5], turn10[c + 4]) >= STEADY_DEG:
                continue
            vmax = up[c - 15:c + 15].max()
            kind = "level" if vmax <= LEVEL_MS else "vertical" if vmax > VERTICAL_MS else None
            if kind:
                rows[kind].append((_jump(w_ane, c), _jump(w_att, c)))
    for kind, label in (("turn", "across a turn"), ("level", "constant heading, level"),
                        ("vertical", "constant heading, climbing or descending")):
        x = np.array(rows[kind])
        print(f"  {label:<42} {len(x):>4} moments: anemometer median {np.median(x[:, 0]):.2f} "
              f"(p90 {np.percentile(x[:, 0], 90):.2f}), attitude {np.median(x[:, 1]):.2f} "
              f"(p90 {np.percentile(x[:, 1], 90):.2f})")


if __name__ == "__main__":
    sys.exit(main())
