// Loss sweep: median landing error of each method against the moment GNSS is lost (x = flight
// time of the loss, y = median error, log scale: errors run from ~1 m to ~10 km), the current
// loss time as a red dashed line, and the distance from home at each moment for reference.
// A click on a moment hands its time to the page (which moves the loss slider).

import { axis, baseLayout, draw } from "./common.js";
import { methodInfo } from "../util.js";
import { len, lenUnit, thresholdLabel } from "../units.js";
import { timeCursorShape } from "./timeseries.js";

// A log axis cannot show 0: the paper preset lands replay exactly home (0 m). Medians below
// this are drawn at it, the hover label keeps the real figure (the caption says so).
export const FLOOR_M = 0.1;
// reference line: the loss-sweep summary counts the moments landing within 20 m
const NEAR_M = 20;
const LOSS_COLOUR = "#b42318";
const TOP_MARGIN_PX = 52;

// the click handler of each plot element: Plotly.react keeps the element and its listeners,
// so the handler is bound once and the callback swapped on later draws
const pickers = new WeakMap();

/** Method ids the sweep has a line for, in the order of the first prepared instant. */
export function sweepMethods(sweep) {
  const first = sweep.instants.find((i) => i.results?.length);
  return first ? first.results.map((r) => r.method) : [];
}

function lossShape(t) {
  return { type: "line", name: "loss-time", xref: "x", yref: "paper", x0: t, x1: t, y0: 0, y1: 1,
    line: { color: LOSS_COLOUR, width: 2, dash: "dash" } };
}
function lossLabel(t) {
  return { name: "loss-time", xref: "x", yref: "paper", x: t, y: 1, yanchor: "bottom", showarrow: false,
    text: `GNSS lost at ${t.toFixed(0)} s`, font: { color: LOSS_COLOUR, size: 11 } };
}

/**
 * Shaded spans of the moments whose return wind differs from the most common one (a late loss
 * leaves too little log for the recorded wind): a jump in the lines there is the wind model
 * changing, not the method.
 */
function windSpans(instants) {
  const counts = {};
  for (const i of instants) if (i.wind_source) counts[i.wind_source] = (counts[i.wind_source] || 0) + 1;
  const main = Object.entries(counts).sort((a, b) => b[1] - a[1])[0]?.[0];
  const spans = [];
  instants.forEach((inst, k) => {
    if (!inst.wind_source || inst.wind_source === main) return;
    const lo = k > 0 ? (instants[k - 1].time_s + inst.time_s) / 2 : inst.time_s;
    const hi = k < instants.length - 1 ? (inst.time_s + instants[k + 1].time_s) / 2 : inst.time_s;
    const last = spans[spans.length - 1];
    if (last && last.source === inst.wind_source && Math.abs(last.hi - lo) < 1e-6) last.hi = hi;
    else spans.push({ source: inst.wind_source, lo, hi });
  });
  return spans;
}

/**
 * Draw the sweep. `lossTime` [s] places the marker; `onPick(time_s)` is called when the user
 * clicks a moment. Sets el.dataset.floored = "true" when a median was drawn at FLOOR_M.
 */
export async function drawLossSweep(el, sweep, lossTime, onPick) {
  const instants = sweep.instants;
  const x = instants.map((i) => i.time_s);
  let floored = false;
  const u = lenUnit();
  const floor = len(FLOOR_M);   // the floor is a display value: 0.1 m or 0.33 ft
  const traces = [{ type: "scatter", mode: "lines", name: "distance", x,
    y: instants.map((i) => (i.error ? null : Math.max(len(i.distance_m), floor))),
    // dark and dotted: the grey of `bearing` must not be mistaken for it
    line: { color: "#1d2733", width: 1.2, dash: "dot" }, meta: "distance",
    hovertemplate: `distance from home %{y:.0f} ${u}<extra></extra>` }];
  for (const method of sweepMethods(sweep)) {
    const info = methodInfo(method);
    const rows = instants.map((i) => (i.results || []).find((r) => r.method === method));
    const real = rows.map((r) => (r && r.feasible !== false && Number.isFinite(r.median_error_m) ? r.median_error_m : null));
    const y = real.map((v) => {
      if (v === null) return null;   // a gap: not prepared, or infeasible at that moment
      if (v < FLOOR_M) floored = true;
      return Math.max(len(v), floor);
    });
    traces.push({ type: "scatter", mode: "lines+markers", name: info.label, meta: method, x, y,
      customdata: rows.map((r, k) => [real[k] === null ? null : len(real[k]), r?.e_over_d_median ?? null]),
      line: { color: info.color, width: 2 }, marker: { color: info.color, size: 4 }, connectgaps: false,
      hovertemplate: `${info.label} %{customdata[0]:.1f} ${u} (e/D %{customdata[1]:.2f})<extra></extra>` });
  }
  const spans = windSpans(instants);
  const layout = baseLayout({
    // room above the plot for the "GNSS lost at" label below Plotly's mode bar (top right,
    // ~30 px): with the default 28 px the label of a late loss sat under the buttons
    margin: { l: 60, r: 16, t: TOP_MARGIN_PX, b: 50 },
    xaxis: axis("flight time of the GNSS loss [s]", { hoverformat: ".1f" }),
    yaxis: axis(`median landing error [${u}]`, { type: "log", dtick: 1, exponentformat: "none" }),
    // one label per moment listing every method: a click anywhere above a moment picks it
    hovermode: "x unified",
    // at phone width the 8 legend entries would take one line each and squeeze the plot: two
    // per line there (the CSS also gives the plot more height)
    legend: { orientation: "h", y: -0.2, x: 0, font: { size: 11 },
      ...(el.clientWidth && el.clientWidth < 600
        ? { x: -0.15, entrywidth: Math.floor((el.clientWidth - 76) / 2) - 40, entrywidthmode: "pixels", font: { size: 10 } } : {}) },
    shapes: [
      lossShape(lossTime),
      { type: "line", name: "near-home", xref: "paper", yref: "y", x0: 0, x1: 1, y0: len(NEAR_M), y1: len(NEAR_M),
        line: { color: "#1a7f37", width: 1, dash: "dot" } },
      // the time cursor of the flight page (a moment hovered on a route or in the time series)
      { ...timeCursorShape(el.dataset.cursorTime ? Number(el.dataset.cursorTime) : null) },
      ...spans.map((sp) => ({ type: "rect", name: "wind-span", layer: "below", xref: "x", yref: "paper",
        x0: sp.lo, x1: sp.hi, y0: 0, y1: 1, fillcolor: "#e8edf2", line: { width: 0 } })),
    ],
    annotations: [lossLabel(lossTime),
      { xref: "paper", yref: "y", x: 1, y: Math.log10(len(NEAR_M)), xanchor: "right", yanchor: "bottom", showarrow: false,
        text: thresholdLabel(NEAR_M), font: { color: "#1a7f37", size: 10 } },
      ...spans.map((sp) => ({ name: "wind-span", xref: "x", yref: "paper", x: (sp.lo + sp.hi) / 2, y: 0, yanchor: "bottom",
        showarrow: false, text: `${sp.source}<br>wind`, font: { color: "#5b6b7c", size: 10 } }))],
    uirevision: "losssweep",
  });
  await draw(el, traces, layout);
  el.dataset.floored = String(floored);
  el.dataset.lossTime = String(lossTime);
  pickers.set(el, onPick);
  if (!el.dataset.clickBound && typeof el.on === "function") {
    el.dataset.clickBound = "true";
    el.on("plotly_click", (ev) => {
      const pick = pickers.get(el);
      const t = ev?.points?.[0]?.x;
      if (pick && Number.isFinite(t)) pick(t);
    });
  }
}

/** Move the time cursor (null hides it) without redrawing the lines. */
export async function setLossSweepCursor(el, t) {
  if (!window.Plotly || el.dataset.rendered !== "true" || !el.layout) return;
  const k = el.layout.shapes.findIndex((sh) => sh.name === "time-cursor");
  if (k < 0) return;
  await window.Plotly.relayout(el, { [`shapes[${k}]`]: timeCursorShape(t) });
  el.dataset.cursorTime = t === null ? "" : String(t);
}

/** Move the loss-time marker without redrawing the lines (no new request either). */
export async function moveLossMarker(el, lossTime) {
  if (!window.Plotly || el.dataset.rendered !== "true" || !el.layout) return;
  const shapes = el.layout.shapes.map((s) => (s.name === "loss-time" ? lossShape(lossTime) : s));
  const annotations = el.layout.annotations.map((a) => (a.name === "loss-time" ? lossLabel(lossTime) : a));
  await window.Plotly.relayout(el, { shapes, annotations });
  el.dataset.lossTime = String(lossTime);
}
