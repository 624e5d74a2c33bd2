// The 2D route on a base map (opt-in: HOMEWIND_TILE_URL). Plotly's MapLibre `scattermap` traces
// over one raster source, the user's XYZ tile server and nothing else: the style below has no
// glyphs, sprites or other sources, and every trace is lines or circle markers (a text label or
// an icon marker would make MapLibre fetch fonts or icons from elsewhere).
//
// Local north/east metres become lat/lon with the projection the tracks were made with (the row's
// `home`: takeoff fix and metres per degree, equirectangular). The landing cloud keeps metres:
// each draw's landing point, each method's CEP50 ring (hover: its radius), and a scale bar in the
// display unit that follows the zoom.

import { baseLayout, draw } from "./common.js";
import { methodInfo } from "../util.js";
import { fmtLen, imperial, FT } from "../units.js";
import { positionAt } from "./route2d.js";

const defined = (a) => Array.isArray(a) && a.some((v) => v !== null && v !== undefined);
const EARTH_M = 40075016.686;   // equatorial circumference [m]; MapLibre's 512 px world at zoom 0
const SCALE_MAX_PX = 110;

/** north/east [m] arrays -> {lat, lon} arrays about `home` (nulls kept: gaps in the line). */
export function toLatLon(home, north, east) {
  const lat = [];
  const lon = [];
  for (let i = 0; i < north.length; i++) {
    const n = north[i];
    const e = east[i];
    const ok = n !== null && e !== null && Number.isFinite(n) && Number.isFinite(e);
    lat.push(ok ? home.lat + n / home.m_per_deg_lat : null);
    lon.push(ok ? home.lon + e / home.m_per_deg_lon : null);
  }
  return { lat, lon };
}

/** The MapLibre style: one raster source (the user's tile server), nothing else to fetch. */
export function tileStyle(map) {
  return {
    version: 8,
    sources: { basemap: { type: "raster", tiles: [map.tile_url], tileSize: 256, attribution: map.attribution || "", maxzoom: 19 } },
    layers: [{ id: "basemap", type: "raster", source: "basemap" }],
  };
}

/** Centre and zoom that fit every point (north/east metres) into a plot of width × height px. */
function fitView(home, points, width, height) {
  let nMin = 0, nMax = 0, eMin = 0, eMax = 0;
  for (const [north, east] of points) {
    for (let i = 0; i < north.length; i++) {
      const n = north[i];
      const e = east[i];
      if (!Number.isFinite(n) || !Number.isFinite(e)) continue;
      if (n < nMin) nMin = n;
      if (n > nMax) nMax = n;
      if (e < eMin) eMin = e;
      if (e > eMax) eMax = e;
    }
  }
  const spanE = Math.max(eMax - eMin, 20) * 1.15;
  const spanN = Math.max(nMax - nMin, 20) * 1.15;
  const mpp0 = (EARTH_M * Math.cos((home.lat * Math.PI) / 180)) / 512;   // m per px at zoom 0
  const zoom = Math.min(Math.log2((mpp0 * Math.max(width, 100)) / spanE), Math.log2((mpp0 * Math.max(height, 100)) / spanN), 19);
  const c = toLatLon(home, [(nMin + nMax) / 2], [(eMin + eMax) / 2]);
  return { center: { lat: c.lat[0], lon: c.lon[0] }, zoom };
}

/** A scale bar (shape + label, paper coordinates) for `zoom` at latitude `lat`, plot `widthPx` wide. */
function scaleBar(lat, zoom, widthPx) {
  const mpp = (EARTH_M * Math.cos((lat * Math.PI) / 180)) / (512 * 2 ** zoom);
  const unit = imperial() ? FT : 1;
  const maxUnits = (SCALE_MAX_PX * mpp) / unit;
  const pow = 10 ** Math.floor(Math.log10(maxUnits));
  const step = [5, 2, 1].map((k) => k * pow).find((v) => v <= maxUnits) || pow;
  const px = (step * unit) / mpp;
  const frac = px / Math.max(widthPx, 1);
  const label = imperial() ? (step >= 5280 ? `${step / 5280} mi` : `${step} ft`) : (step >= 1000 ? `${step / 1000} km` : `${step} m`);
  return {
    shapes: [{ type: "line", name: "scale-bar", xref: "paper", yref: "paper", x0: 0.02, x1: 0.02 + frac, y0: 0.04, y1: 0.04,
      line: { color: "#1d2733", width: 3 } }],
    annotations: [{ name: "scale-bar", xref: "paper", yref: "paper", x: 0.02 + frac / 2, y: 0.05, yanchor: "bottom", showarrow: false,
      text: label, font: { size: 11, color: "#1d2733" }, bgcolor: "rgba(255,255,255,0.8)" }],
    step, label,
  };
}

function ring(home, radius, n = 72) {
  const north = [];
  const east = [];
  for (let i = 0; i <= n; i++) {
    const a = (2 * Math.PI * i) / n;
    north.push(radius * Math.cos(a));
    east.push(radius * Math.sin(a));
  }
  return toLatLon(home, north, east);
}

const hoverLen = (lat, lon, home) => {
  // hover text in the display unit: east / north of home
  const n = (lat - home.lat) * home.m_per_deg_lat;
  const e = (lon - home.lon) * home.m_per_deg_lon;
  return `east ${fmtLen(e)}, north ${fmtLen(n)}`;
};

// The time cursor is a MapLibre layer of our own, not a Plotly trace: restyling any scattermap trace
// rebuilds every trace's layers (≈ 300 ms on the 30-minute flight in software WebGL), while setting
// the data of one GeoJSON source is a single repaint. Plotly keeps layers it did not make until it
// changes the style; then the next call adds it again.
const CURSOR_ID = "homewind-time-cursor";

function cursorData(home, pos) {
  const ll = pos ? toLatLon(home, [pos.north], [pos.east]) : null;
  return { type: "FeatureCollection",
    features: ll ? [{ type: "Feature", properties: {}, geometry: { type: "Point", coordinates: [ll.lon[0], ll.lat[0]] } }] : [] };
}

/** Mark the drone's position at time `t` on the map (null hides it). */
export async function setMapCursor(el, series, t, home) {
  const m = el._fullLayout?.map?._subplot?.map;
  if (!m || el.dataset.rendered !== "true") return;
  const pos = t === null ? null : positionAt(series, t);
  const data = cursorData(home, pos);
  const source = m.getSource(CURSOR_ID);
  if (source) {
    source.setData(data);
  } else {
    m.addSource(CURSOR_ID, { type: "geojson", data });
    m.addLayer({ id: CURSOR_ID, type: "circle", source: CURSOR_ID,
      paint: { "circle-radius": 8, "circle-color": "#b42318", "circle-stroke-color": "#ffffff", "circle-stroke-width": 2 } });
  }
  el.dataset.cursorTime = pos ? String(pos.t) : "";
}

/**
 * Draw the route on the base map. `home` from the flight row, `map` from GET /api/config.
 * Trace names match the plain 2D route, so the legend reads the same.
 */
export async function drawRouteMap(el, series, result, { home, map }) {
  const traces = [];
  const points = [];
  const line = (name, north, east, color, width, extra = {}) => {
    const ll = toLatLon(home, north, east);
    points.push([north, east]);
    traces.push({ type: "scattermap", mode: "lines", name, lat: ll.lat, lon: ll.lon, line: { color, width },
      text: ll.lat.map((la, i) => (la === null ? "" : hoverLen(la, ll.lon[i], home))),
      hovertemplate: `${name}<br>%{text}<extra></extra>`, ...extra });
  };
  if (defined(series.gnss_north)) line("GNSS track (truth)", series.gnss_north, series.gnss_east, "#5b6b7c", 4, { customdata: series.t,
    hovertemplate: "GNSS<br>t %{customdata:.0f} s<br>%{text}<extra></extra>" });
  line("Dead-reckoned track", series.north, series.east, "#1d2733", 1.5, { customdata: series.t,
    hovertemplate: "dead reckoning<br>t %{customdata:.0f} s<br>%{text}<extra></extra>" });
  traces.push({ type: "scattermap", mode: "markers", name: "Home (takeoff)", lat: [home.lat], lon: [home.lon],
    marker: { size: 14, color: "#f2b705" }, hovertemplate: "home<extra></extra>" });
  if (result) {
    const L = result.loss;
    const ll = toLatLon(home, [L.believed_north, L.true_north], [L.believed_east, L.true_east]);
    traces.push({ type: "scattermap", mode: "markers", name: `GNSS lost (t0 = ${L.time_s.toFixed(0)} s)`, lat: ll.lat, lon: ll.lon,
      text: ["believed position", "true position"], marker: { size: [9, 13], color: ["#b42318", "rgba(180,35,24,0.45)"] },
      hovertemplate: "%{text}<extra>GNSS lost</extra>" });
    for (const r of result.results) {
      const info = methodInfo(r.method);
      if (r.route && r.route.north?.length) {
        line(`${info.label} return`, r.route.north, r.route.east, info.color, 2.5, { legendgroup: r.method });
        const n = r.route.north.length - 1;
        const end = toLatLon(home, [r.route.north[n]], [r.route.east[n]]);
        traces.push({ type: "scattermap", mode: "markers", name: `${info.label} landing`, legendgroup: r.method, showlegend: false,
          lat: end.lat, lon: end.lon, marker: { size: 11, color: info.color },
          hovertemplate: `${info.label} landing (draw 0)<br>${hoverLen(end.lat[0], end.lon[0], home)}<extra></extra>` });
      }
      // the landing cloud: every draw, and the CEP50 ring in metres around home
      if (r.landings && r.landings.north?.length) {
        const c = toLatLon(home, r.landings.north, r.landings.east);
        points.push([r.landings.north, r.landings.east]);
        traces.push({ type: "scattermap", mode: "markers", name: `${info.label} landings`, legendgroup: r.method, showlegend: false,
          lat: c.lat, lon: c.lon, marker: { size: 5, color: info.color, opacity: 0.55 },
          text: (r.landings.error_m || []).map((e) => `error ${fmtLen(e)}`),
          hovertemplate: `${info.label} draw<br>%{text}<extra></extra>` });
        const radius = r.landing_error_m?.median;
        if (radius >= 0.01) {
          const g = ring(home, radius);
          traces.push({ type: "scattermap", mode: "lines", name: `${info.label} CEP50`, legendgroup: r.method, showlegend: false,
            lat: g.lat, lon: g.lon, line: { color: info.color, width: 1.5 },
            hovertemplate: `${info.label} CEP50: half the draws within ${fmtLen(radius)} of home<extra></extra>` });
        }
      }
    }
  }
  const width = el.clientWidth || 600;
  const height = el.clientHeight || 500;
  const margin = { l: 8, r: 8, t: 8, b: 8 };
  // keep the user's pan and zoom across redraws (a new result): fit only the first time
  const kept = el._fullLayout?.map && el.dataset.mapFitted === "true"
    ? { center: { ...el._fullLayout.map.center }, zoom: el._fullLayout.map.zoom } : null;
  const view = kept || fitView(home, points, width - margin.l - margin.r, height - margin.t - margin.b);
  const bar = scaleBar(view.center.lat, view.zoom, width - margin.l - margin.r);
  const layout = baseLayout({
    margin,
    map: { style: tileStyle(map), center: view.center, zoom: view.zoom },
    legend: { orientation: "h", y: -0.01, yanchor: "top", x: 0, font: { size: 11 } },
    shapes: bar.shapes,
    annotations: bar.annotations,
    uirevision: "routemap",
  });
  await draw(el, traces, layout);
  // a cursor set before this redraw stays where it was
  if (el.dataset.cursorTime) await setMapCursor(el, series, Number(el.dataset.cursorTime), home);
  el.dataset.mapFitted = "true";
  el.dataset.map = "true";
  el.dataset.scale = bar.label;
  if (!el.dataset.scaleBound && typeof el.on === "function") {
    el.dataset.scaleBound = "true";
    el.on("plotly_relayout", (ev) => {
      const zoom = ev?.["map.zoom"];
      if (!Number.isFinite(zoom)) return;
      const lat = ev["map.center"]?.lat ?? el._fullLayout.map.center.lat;
      const b = scaleBar(lat, zoom, el._fullLayout._size.w);
      el.dataset.scale = b.label;
      window.Plotly.relayout(el, { shapes: b.shapes, annotations: b.annotations });
    });
  }
}
