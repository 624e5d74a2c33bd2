// α/β sweep: heatmap of wpm's median landing error (paper's four settings marked) and the
// paper-style line plot along α + β = 1.

import { axis, baseLayout, draw } from "./common.js";
import { len, lenUnit } from "../units.js";

const grid = (z) => z.map((row) => row.map((v) => (v === null ? null : len(v))));

// ColorBrewer YlOrRd, low -> high
export const ERROR_SCALE = [[0, "#ffffcc"], [0.25, "#fed976"], [0.5, "#fd8d3c"], [0.75, "#e31a1c"], [1, "#800026"]];

export async function drawHeatmap(el, sw, current) {
  const traces = [
    // light = small error, dark red = large: plotly.js's own "YlOrRd" runs the other way
    // (dark red at the minimum), which read as "red = best" to a pilot
    { type: "heatmap", x: sw.betas, y: sw.alphas, z: grid(sw.median_error_m), colorscale: ERROR_SCALE,
      ...(top(grid(sw.median_error_m)) < len(MIN_SPAN_M) ? { zauto: false, zmin: 0, zmax: len(MIN_SPAN_M) } : {}),
      colorbar: { title: { text: `median<br>error [${lenUnit()}]`, side: "right" }, thickness: 12 },
      hovertemplate: `α %{y:.2f}, β %{x:.2f}<br>median error %{z:.1f} ${lenUnit()}<extra></extra>` },
    { type: "scatter", mode: "markers", name: "paper's settings",
      x: sw.paper_settings.map((p) => p.beta), y: sw.paper_settings.map((p) => p.alpha),
      text: sw.paper_settings.map((p) => `${len(p.median_error_m).toFixed(1)} ${lenUnit()}`),
      marker: { symbol: "circle-open", size: 11, color: "#1d2733", line: { width: 2 } },
      hovertemplate: "paper: α %{y:.2f}, β %{x:.2f}<br>median %{text}<extra></extra>" },
  ];
  if (current) {
    traces.push({ type: "scatter", mode: "markers", name: "your α, β", x: [current.beta], y: [current.alpha],
      marker: { symbol: "x", size: 12, color: "#1f6feb", line: { width: 2 } },
      hovertemplate: "your setting: α %{y:.2f}, β %{x:.2f}<extra></extra>" });
  }
  const layout = baseLayout({
    xaxis: axis("β (airflow-ratio weight)"),
    yaxis: axis("α (reversed-speed weight)"),
    legend: { orientation: "h", y: -0.22, x: 0 },
    uirevision: "heatmap",
  });
  await draw(el, traces, layout);
}

// The paper preset lands wpm exactly home along α + β = 1: medians of ~1e-14 m (floating-point
// zero). Left to itself Plotly scales the axis to them and labels it "10f … 70f" (femto): the
// axis (and the colour bar) always spans at least 0 … 1 m, so such a line reads as 0.
export const MIN_SPAN_M = 1;
const top = (values) => Math.max(0, ...values.flat().filter((v) => v !== null && Number.isFinite(v)));

export async function drawLine(el, sw) {
  const settings = sw.paper_settings.filter((p) => Math.abs(p.alpha + p.beta - 1) < 1e-6);
  const traces = [
    { type: "scatter", mode: "lines+markers", name: "wpm, α + β = 1", x: sw.line.alpha, y: sw.line.median_error_m.map(len),
      line: { color: "#9467bd" }, hovertemplate: `α %{x:.2f} (β = 1 − α)<br>median %{y:.1f} ${lenUnit()}<extra></extra>` },
    { type: "scatter", mode: "markers", name: "paper's settings", x: settings.map((p) => p.alpha), y: settings.map((p) => len(p.median_error_m)),
      marker: { size: 10, color: "#1d2733", symbol: "circle-open", line: { width: 2 } },
      hovertemplate: `paper: α %{x:.2f}<br>median %{y:.1f} ${lenUnit()}<extra></extra>` },
  ];
  const layout = baseLayout({
    xaxis: axis("α  (β = 1 − α)", { autorange: "reversed" }),
    // under 1 m everywhere: a fixed 0 … 1 m (3.3 ft) range instead of femto-metre ticks
    yaxis: axis(`median landing error [${lenUnit()}]`, top(traces.map((t) => t.y)) < len(MIN_SPAN_M)
      ? { range: [0, len(MIN_SPAN_M)], autorange: false } : { rangemode: "tozero" }),
    uirevision: "line",
  });
  await draw(el, traces, layout);
}
