// Time series, stacked panels sharing the time axis: ground velocity, airflow, wind estimate,
// height. The GNSS-loss moment is a red vertical line through all panels, which can be dragged
// (a handle laid over the plot: the same path as the loss slider); a grey line is the time cursor
// (the moment hovered on a route).

import { axis, baseLayout, draw } from "./common.js";
import { lenArr, lenUnit, speedArr, speedUnit } from "../units.js";

const defined = (a) => Array.isArray(a) && a.some((v) => v !== null && v !== undefined);
const LOSS_COLOUR = "#b42318";
// layout.shapes: [0] the loss line, [1] the time cursor (hidden until a time is set)
const LOSS = 0;
const CURSOR = 1;

function lossShape(t) {
  return { type: "line", name: "loss-time", xref: "x", yref: "paper", x0: t ?? 0, x1: t ?? 0, y0: 0, y1: 1, visible: t !== null && t !== undefined,
    line: { color: LOSS_COLOUR, width: 2, dash: "dash" } };
}
function lossLabel(t) {
  return { name: "loss-time", xref: "x", yref: "paper", x: t ?? 0, y: 1, yanchor: "bottom", showarrow: false, visible: t !== null && t !== undefined,
    text: `GNSS lost, t0 = ${(t ?? 0).toFixed(0)} s`, font: { color: LOSS_COLOUR, size: 11 } };
}
export function timeCursorShape(t) {
  return { type: "line", name: "time-cursor", xref: "x", yref: "paper", x0: t ?? 0, x1: t ?? 0, y0: 0, y1: 1, visible: t !== null && t !== undefined,
    line: { color: "#1d2733", width: 1.5 } };
}

export async function drawTimeseries(el, series, lossTime) {
  const v = speedUnit();
  const panels = [{ title: `ground velocity [${v}]`, conv: speedArr, lines: [["v_north", "v north", "#1f77b4"], ["v_east", "v east", "#ff7f0e"], ["v_up", "v up", "#2ca02c"]] }];
  if (defined(series.airflow_north)) panels.push({ title: `airflow [${v}]`, conv: speedArr, lines: [["airflow_north", "airflow north", "#17becf"], ["airflow_east", "airflow east", "#bcbd22"]] });
  // the wind panel: ours (from the anemometer or the attitude) and, where the export has it, DJI's
  // own estimate as a dotted comparison line (never used as the truth)
  const src = series.airflow_source === "attitude" ? " (from attitude)" : "";
  const windLines = [["wind_north", `wind north${src} (towards)`, "#9467bd"], ["wind_east", `wind east${src} (towards)`, "#8c564b"]];
  if (defined(series.dji_wind_north)) windLines.push(["dji_wind_north", "DJI's estimate, north", "#9467bd", "dot"], ["dji_wind_east", "DJI's estimate, east", "#8c564b", "dot"]);
  if (defined(series.wind_north) || defined(series.dji_wind_north)) panels.push({ title: `wind estimate [${v}]`, conv: speedArr, lines: windLines });
  panels.push({ title: `height [${lenUnit()}]`, conv: lenArr, lines: [["height", "height above takeoff", "#1d2733"]] });

  const n = panels.length;
  const gap = 0.05;
  const h = (1 - gap * (n - 1)) / n;
  const traces = [];
  const cursorT = el.dataset.cursorTime ? Number(el.dataset.cursorTime) : null;
  const layout = baseLayout({
    margin: { l: 62, r: 16, t: 16, b: 40 },
    hovermode: "x unified",
    legend: { orientation: "h", y: -0.08, x: 0, font: { size: 11 } },
    shapes: [lossShape(lossTime), timeCursorShape(cursorT)],
    annotations: [lossLabel(lossTime)],
    uirevision: "timeseries",
  });
  panels.forEach((p, i) => {
    const key = i === 0 ? "" : String(i + 1);
    const top = 1 - i * (h + gap);
    layout[`yaxis${key}`] = axis(p.title, { domain: [top - h, top], title: { text: p.title, font: { size: 11 }, standoff: 4 } });
    layout[`xaxis${key}`] = axis(i === n - 1 ? "time since first sample [s]" : "", {
      anchor: `y${key}`, matches: i === 0 ? undefined : "x", showticklabels: i === n - 1,
    });
    for (const [field, name, color, dash] of p.lines) {
      if (!defined(series[field])) continue;
      traces.push({ type: "scatter", mode: "lines", name, x: series.t, y: p.conv(series[field]), xaxis: `x${key}`, yaxis: `y${key}`,
        line: { color, width: 1.3, dash: dash || "solid" }, hovertemplate: `%{y:.2f}<extra>${name}</extra>` });
    }
  });
  el.style.height = `${140 * n + 80}px`;
  await draw(el, traces, layout);
  el.dataset.lossTime = lossTime === null || lossTime === undefined ? "" : String(lossTime);
  el.dispatchEvent(new CustomEvent("homewind:drawn"));
}

/** Move the time cursor (null hides it): one shape relayout, no trace redrawn. */
export async function setTimeCursor(el, t) {
  if (!window.Plotly || el.dataset.rendered !== "true" || !el.layout) return;
  await window.Plotly.relayout(el, { [`shapes[${CURSOR}]`]: timeCursorShape(t) });
  el.dataset.cursorTime = t === null ? "" : String(t);
}

/** Move the loss line and its label (while dragging: no new request, no redraw). */
export async function moveLossLine(el, t) {
  if (!window.Plotly || el.dataset.rendered !== "true" || !el.layout) return;
  await window.Plotly.relayout(el, { [`shapes[${LOSS}]`]: lossShape(t), "annotations[0]": lossLabel(t) });
  el.dataset.lossTime = String(t);
}

/**
 * A handle over the loss line: drag it (mouse, touch or pen), or focus it and use the arrow keys,
 * to move the GNSS-loss time. `onMove(t)` while dragging (the line follows), `onDrop(t)` once let
 * go: the caller sets the loss time there, which is the slider's and the URL's state.
 * `wrap` is a positioned parent of `el`; `duration` [s] bounds the time; `signal` (the view's) removes the
 * window listener when the view goes.
 */
export function attachLossDrag(wrap, el, { duration, onMove, onDrop, signal }) {
  const handle = document.createElement("div");
  handle.className = "loss-handle";
  handle.id = "loss-handle";
  handle.tabIndex = 0;
  handle.setAttribute("role", "slider");
  handle.setAttribute("aria-label", "GNSS lost at (drag to move)");
  handle.setAttribute("aria-valuemin", "0");
  handle.setAttribute("aria-valuemax", String(Math.round(duration)));
  handle.title = "Drag to move the moment GNSS is lost";
  handle.hidden = true;
  wrap.append(handle);
  const xa = () => el._fullLayout?.xaxis;
  const place = () => {
    const ax = xa();
    const t = el.dataset.lossTime === "" || el.dataset.lossTime === undefined ? null : Number(el.dataset.lossTime);
    if (!ax || t === null || el.dataset.rendered !== "true") { handle.hidden = true; return; }
    const size = el._fullLayout._size;
    handle.hidden = false;
    handle.style.left = `${el.offsetLeft + ax._offset + ax.l2p(t) - 7}px`;
    handle.style.top = `${el.offsetTop + size.t}px`;
    handle.style.height = `${size.h}px`;
    handle.setAttribute("aria-valuenow", String(Math.round(t)));
    handle.setAttribute("aria-valuetext", `${t.toFixed(1)} s`);
  };
  const timeAt = (clientX) => {
    const ax = xa();
    const rect = el.getBoundingClientRect();
    const t = ax.p2l(clientX - rect.left - ax._offset);
    return Math.min(Math.max(Math.round(t * 10) / 10, 0), duration);
  };
  let dragging = false;
  let pending = null;
  let frame = 0;
  const follow = (t) => {
    pending = t;
    if (frame) return;
    frame = requestAnimationFrame(async () => {
      frame = 0;
      const tt = pending;
      await moveLossLine(el, tt);
      place();
      if (onMove) onMove(tt);
    });
  };
  handle.addEventListener("pointerdown", (ev) => {
    ev.preventDefault();
    dragging = true;
    handle.setPointerCapture(ev.pointerId);
    handle.classList.add("dragging");
  });
  handle.addEventListener("pointermove", (ev) => { if (dragging) follow(timeAt(ev.clientX)); });
  const finish = (ev) => {
    if (!dragging) return;
    dragging = false;
    handle.classList.remove("dragging");
    const t = timeAt(ev.clientX);
    pending = t;
    moveLossLine(el, t).then(place);
    onDrop(t);
  };
  handle.addEventListener("pointerup", finish);
  handle.addEventListener("pointercancel", finish);
  handle.addEventListener("keydown", (ev) => {
    const step = ev.shiftKey ? 10 : 1;
    const now = Number(el.dataset.lossTime || 0);
    let t = null;
    if (ev.key === "ArrowLeft" || ev.key === "ArrowDown") t = Math.max(0, now - step);
    else if (ev.key === "ArrowRight" || ev.key === "ArrowUp") t = Math.min(duration, now + step);
    if (t === null) return;
    ev.preventDefault();
    moveLossLine(el, t).then(place);
    onDrop(t);
  });
  el.addEventListener("homewind:drawn", place);
  // called after drawTimeseries, so Plotly's event hooks exist (el.on)
  if (typeof el.on === "function") el.on("plotly_relayout", place);
  // the view's signal ends with the view: no listener (and no old plot) outlives it
  window.addEventListener("resize", () => requestAnimationFrame(place), { signal });
  return { place, handle };
}
