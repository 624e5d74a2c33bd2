// 2D route, map-like: east to the right, north up, equal axes (1 m = 1 m).
// GNSS track, dead-reckoned track, home, loss point (believed and true), each method's
// return route (draw 0, true path) and its landing point.

import { axis, baseLayout, draw } from "./common.js";
import { methodInfo } from "../util.js";
import { len, lenArr, lenUnit } from "../units.js";

const defined = (a) => Array.isArray(a) && a.some((v) => v !== null && v !== undefined);

/** Traces of the forward flight from the series (GNSS + dead reckoning); customdata = time [s]. */
function forwardTraces(series) {
  const traces = [];
  const u = lenUnit();
  if (defined(series.gnss_north)) {
    traces.push({ type: "scatter", mode: "lines", name: "GNSS track (truth)", x: lenArr(series.gnss_east), y: lenArr(series.gnss_north),
      line: { color: "#9aa5b1", width: 3 }, customdata: series.t,
      hovertemplate: `GNSS<br>t %{customdata:.0f} s<br>east %{x:.1f} ${u}<br>north %{y:.1f} ${u}<extra></extra>` });
  }
  traces.push({ type: "scatter", mode: "lines", name: "Dead-reckoned track", x: lenArr(series.east), y: lenArr(series.north),
    line: { color: "#1d2733", width: 1.5, dash: "dot" },
    customdata: series.t, hovertemplate: `dead reckoning<br>t %{customdata:.0f} s<br>east %{x:.1f} ${u}<br>north %{y:.1f} ${u}<extra></extra>` });
  traces.push({ type: "scatter", mode: "markers", name: "Home (takeoff)", x: [0], y: [0],
    marker: { symbol: "star", size: 16, color: "#f2b705", line: { color: "#1d2733", width: 1 } },
    hovertemplate: "home<extra></extra>" });
  return traces;
}

/** Expected trace count for a series + result (the tests check the plot against it). */
export function route2dTraceCount(series, result) {
  const gnss = defined(series.gnss_north) ? 1 : 0;
  if (!result) return gnss + 2;
  return gnss + 2 + 1 + 2 * result.results.filter((r) => r.route && r.route.north?.length).length;
}

/**
 * Where the drone was at flight time `t` [s] on the series' samples (the nearest one before or at t):
 * {i, t, north, east, up} in metres, the GNSS position when the log has one, else the dead-reckoned.
 */
export function positionAt(series, t) {
  const ts = series.t;
  let lo = 0;
  let hi = ts.length - 1;
  if (t <= ts[0]) hi = 0;
  while (lo < hi) {   // last index with ts[i] <= t
    const mid = (lo + hi + 1) >> 1;
    if (ts[mid] <= t) lo = mid;
    else hi = mid - 1;
  }
  const i = hi;
  const gn = series.gnss_north?.[i];
  const ge = series.gnss_east?.[i];
  const gnss = gn !== null && gn !== undefined && Number.isFinite(gn) && Number.isFinite(ge);
  return { i, t: ts[i], north: gnss ? gn : series.north[i], east: gnss ? ge : series.east[i], up: series.up?.[i] ?? 0, gnss };
}

function cursorShape(pos) {
  // a ring of fixed pixel size at a data position: relayout of one shape, no trace redrawn
  return { type: "circle", name: "time-cursor", xref: "x", yref: "y", xsizemode: "pixel", ysizemode: "pixel",
    xanchor: pos ? len(pos.east) : 0, yanchor: pos ? len(pos.north) : 0, x0: -8, x1: 8, y0: -8, y1: 8,
    visible: !!pos, line: { color: "#b42318", width: 2.5 }, fillcolor: "rgba(255,255,255,0.6)" };
}

/** Mark the drone's position at time `t` (null hides the mark). */
export async function setRouteCursor(el, series, t) {
  if (!window.Plotly || el.dataset.rendered !== "true" || !el.layout) return;
  const pos = t === null ? null : positionAt(series, t);
  await window.Plotly.relayout(el, { "shapes[0]": cursorShape(pos) });
  el.dataset.cursorTime = pos ? String(pos.t) : "";
}

export async function drawRoute2d(el, series, result) {
  const traces = forwardTraces(series);
  const u = lenUnit();
  if (result) {
    const L = result.loss;
    traces.push({ type: "scatter", mode: "markers", name: `GNSS lost (t0 = ${L.time_s.toFixed(0)} s)`,
      x: [len(L.believed_east), len(L.true_east)], y: [len(L.believed_north), len(L.true_north)],
      text: ["believed position", "true position"],
      marker: { symbol: ["x", "circle-open"], size: 12, color: "#b42318", line: { width: 2 } },
      hovertemplate: `%{text}<br>east %{x:.1f} ${u}<br>north %{y:.1f} ${u}<extra>GNSS lost</extra>` });
    for (const r of result.results) {
      if (!r.route || !r.route.north?.length) continue;
      const info = methodInfo(r.method);
      const n = r.route.north.length - 1;
      traces.push({ type: "scatter", mode: "lines", name: `${info.label} return`, legendgroup: r.method,
        x: lenArr(r.route.east), y: lenArr(r.route.north), line: { color: info.color, width: 2 },
        hovertemplate: `${info.label}<br>east %{x:.1f} ${u}<br>north %{y:.1f} ${u}<extra></extra>` });
      traces.push({ type: "scatter", mode: "markers", name: `${info.label} landing`, legendgroup: r.method, showlegend: false,
        x: [len(r.route.east[n])], y: [len(r.route.north[n])], marker: { symbol: "diamond", size: 10, color: info.color, line: { color: "#fff", width: 1 } },
        hovertemplate: `${info.label} landing (draw 0)<br>east %{x:.1f} ${u}<br>north %{y:.1f} ${u}<extra></extra>` });
    }
  }
  // the time cursor survives a redraw (a new result) where it was
  const t = el.dataset.cursorTime ? Number(el.dataset.cursorTime) : null;
  const layout = baseLayout({
    xaxis: axis(`east [${u}]`),
    yaxis: axis(`north [${u}]`, { scaleanchor: "x", scaleratio: 1 }),
    shapes: [cursorShape(t === null ? null : positionAt(series, t))],
    uirevision: "route2d",
  });
  await draw(el, traces, layout);
}
