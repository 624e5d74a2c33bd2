// 3D route: east, north, up (height above takeoff) in metres, true proportions.

import { baseLayout, draw, hasWebGL } from "./common.js";
import { methodInfo } from "../util.js";
import { len, lenArr, lenUnit } from "../units.js";
import { positionAt } from "./route2d.js";

const CURSOR = "time cursor";
// at most this many labels on the up axis
export const Z_TICKS = 5;
function cursorTrace(series, t) {
  const pos = t === null ? null : positionAt(series, t);
  return { type: "scatter3d", mode: "markers", name: CURSOR, showlegend: false, hoverinfo: "skip",
    x: pos ? [len(pos.east)] : [], y: pos ? [len(pos.north)] : [], z: pos ? [len(pos.up)] : [],
    marker: { size: 6, color: "#b42318", symbol: "circle" } };
}

/** Mark the drone's position at time `t` in the 3D scene (added on first use, then restyled). */
export async function setRoute3dCursor(el, series, t) {
  if (!window.Plotly || el.dataset.rendered !== "true" || !el.data) return;
  const trace = cursorTrace(series, t);
  const idx = el.data.findIndex((d) => d.name === CURSOR);
  if (idx < 0) await window.Plotly.addTraces(el, trace);
  else await window.Plotly.restyle(el, { x: [trace.x], y: [trace.y], z: [trace.z] }, [idx]);
  el.dataset.cursorTime = t === null ? "" : String(t);
}

export function route3dTraceCount(series, result) {
  return 2 + (result ? 1 + result.results.filter((r) => r.route && r.route.north?.length).length : 0);
}

export async function drawRoute3d(el, series, result) {
  if (!hasWebGL()) {
    el.textContent = "The 3D view needs WebGL, which this browser does not offer.";
    el.dataset.rendered = "true";
    return;
  }
  const u = lenUnit();
  const traces = [
    { type: "scatter3d", mode: "lines", name: "Dead-reckoned track", x: lenArr(series.east), y: lenArr(series.north), z: lenArr(series.up),
      line: { color: "#1d2733", width: 3 }, customdata: series.t,
      hovertemplate: `t %{customdata:.0f} s<br>east %{x:.1f} ${u}<br>north %{y:.1f} ${u}<br>up %{z:.1f} ${u}<extra>forward</extra>` },
    { type: "scatter3d", mode: "markers", name: "Home", x: [0], y: [0], z: [0],
      marker: { size: 6, color: "#f2b705", symbol: "diamond" }, hovertemplate: "home<extra></extra>" },
  ];
  if (result) {
    const L = result.loss;
    const i = Math.min(L.index ?? 0, (result.forward?.up?.length || 1) - 1);
    const up0 = result.forward?.up?.[result.forward.up.length - 1] ?? result.forward?.up?.[i] ?? 0;
    traces.push({ type: "scatter3d", mode: "markers", name: "GNSS lost (believed)", x: [len(L.believed_east)], y: [len(L.believed_north)], z: [len(up0)],
      marker: { size: 5, color: "#b42318", symbol: "x" }, hovertemplate: "GNSS lost<extra></extra>" });
    for (const r of result.results) {
      if (!r.route || !r.route.north?.length) continue;
      const info = methodInfo(r.method);
      traces.push({ type: "scatter3d", mode: "lines", name: `${info.label} return`, x: lenArr(r.route.east), y: lenArr(r.route.north), z: lenArr(r.route.up),
        line: { color: info.color, width: 4 },
        hovertemplate: `${info.label}<br>east %{x:.1f} ${u}<br>north %{y:.1f} ${u}<br>up %{z:.1f} ${u}<extra></extra>` });
    }
  }
  // True proportions flatten a 600 m flight at 40 m height into a line: keep x/y true and
  // give the height at least a quarter of the horizontal extent (the caption says so).
  const span = (a) => {
    const v = (a || []).filter((x) => x !== null && Number.isFinite(x));
    return v.length ? Math.max(...v) - Math.min(...v) : 0;
  };
  const xr = Math.max(span(series.east), 1);
  const yr = Math.max(span(series.north), 1);
  const zr = Math.max(span(series.up), 1);
  const big = Math.max(xr, yr);
  const zRatio = Math.max(zr / big, 0.25);
  el.dataset.heightExaggeration = (zRatio / (zr / big)).toFixed(1);
  const layout = baseLayout({
    margin: { l: 0, r: 0, t: 10, b: 0 },
    legend: { orientation: "h", y: 0, x: 0, font: { size: 11 } },
    scene: {
      xaxis: { title: { text: `east [${u}]` } }, yaxis: { title: { text: `north [${u}]` } }, // the up axis is short (a quarter of the box at least): with Plotly's own
      // count the labels of 0 … 160 ft (every 20 ft) ran into each other
      zaxis: { title: { text: `up [${u}]` }, nticks: Z_TICKS },
      aspectmode: "manual",
      aspectratio: { x: xr / big, y: yr / big, z: zRatio },
      camera: { eye: { x: -1.2, y: -1.6, z: 0.9 } },
    },
    uirevision: "route3d",
  });
  // a time cursor set before this redraw stays (a new result, or the tab opened after a hover)
  if (el.dataset.cursorTime) traces.push(cursorTrace(series, Number(el.dataset.cursorTime)));
  await draw(el, traces, layout);
}
