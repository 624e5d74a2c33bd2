// Landing cloud: where every draw of each method landed, relative to home (east/north m,
// equal axes), with the CEP50 (median error) and R95 (95th percentile) circles around home.

import { axis, baseLayout, circle, draw } from "./common.js";
import { methodInfo } from "../util.js";
import { len, lenArr, lenUnit } from "../units.js";

// Below this half-width [m] the cloud is drawn at ±1 m: a paper-preset cloud at exactly home
// (errors of 1e-16 m) would otherwise get axes of ±2e-16 m. Circles under 1 cm (the API rounds
// to 1 mm; nobody lands a drone to a centimetre) are not drawn.
const MIN_HALF_WIDTH_M = 1;
const MIN_CIRCLE_M = 0.01;

export async function drawCloud(el, result) {
  const u = lenUnit();
  const traces = [{ type: "scatter", mode: "markers", name: "home", x: [0], y: [0],
    marker: { symbol: "star", size: 14, color: "#f2b705", line: { color: "#1d2733", width: 1 } }, hovertemplate: "home<extra></extra>" }];
  let extent = 0;
  for (const r of result.results) {
    if (!r.landings || !r.landings.north?.length) continue;
    for (const v of [...r.landings.east, ...r.landings.north]) if (Number.isFinite(v)) extent = Math.max(extent, Math.abs(v));
    const info = methodInfo(r.method);
    traces.push({ type: "scatter", mode: "markers", name: info.label, legendgroup: r.method,
      x: lenArr(r.landings.east), y: lenArr(r.landings.north), customdata: lenArr(r.landings.error_m),
      marker: { size: 6, color: info.color, opacity: 0.65 },
      hovertemplate: `${info.label}<br>east %{x:.1f} ${u}, north %{y:.1f} ${u}<br>error %{customdata:.1f} ${u}<extra></extra>` });
    for (const [label, radius, dash] of [["CEP50", r.landing_error_m?.median, "solid"], ["R95", r.landing_error_m?.p95, "dot"]]) {
      if (!(radius >= MIN_CIRCLE_M)) continue;
      extent = Math.max(extent, radius);
      const c = circle(len(radius));
      traces.push({ type: "scatter", mode: "lines", name: `${info.label} ${label}`, legendgroup: r.method, showlegend: false,
        x: c.x, y: c.y, line: { color: info.color, width: 1, dash }, hoverinfo: "skip" });
    }
  }
  const fixed = extent < MIN_HALF_WIDTH_M ? { range: [-len(MIN_HALF_WIDTH_M), len(MIN_HALF_WIDTH_M)] } : {};
  const layout = baseLayout({
    xaxis: axis(`east of home [${u}]`, fixed),
    yaxis: axis(`north of home [${u}]`, { scaleanchor: "x", scaleratio: 1, ...fixed }),
    uirevision: "cloud",
  });
  await draw(el, traces, layout);
}
