// Flight view: summary cards, 2D/3D routes, time series, results table, landing cloud, the
// loss sweep (error vs moment of GNSS loss) and the α/β sweep, driven by the controls. Every change rewrites the URL, then (debounced 300 ms)
// re-runs the rescue; a newer request aborts the stale one, and the one in flight is shown.

import * as api from "../api.js";
import { writeParams } from "../state.js";
import { h, errorBox, download, debounce, isAbort, localWhen, num, pct } from "../util.js";
import { applyServerDefaults, buildControls, normalisePresets, paramsFromState, requestFromState, stateFromParams, PRESET_TEXT, CHRONO_NOTE } from "../controls.js";
import { resultsTable, sweepSummaryTable } from "../table.js";
import { plainVerdict, summaryCards, verdictLine, warningsBox } from "../summary.js";
import { drawRoute2d, setRouteCursor } from "../plots/route2d.js";
import { drawRouteMap, setMapCursor } from "../plots/routemap.js";
import { drawRoute3d, setRoute3dCursor } from "../plots/route3d.js";
import { attachLossDrag, drawTimeseries, moveLossLine, setTimeCursor } from "../plots/timeseries.js";
import { drawHeatmap, drawLine } from "../plots/heatmap.js";
import { drawCloud } from "../plots/cloud.js";
import { drawLossSweep, moveLossMarker, setLossSweepCursor, FLOOR_M } from "../plots/losssweep.js";
import { getConfig } from "../config.js";
import { fmtDistance, fmtSpeed, lenUnit, thresholdLabel, unitsText } from "../units.js";

const DEBOUNCE_MS = 300;
// points per plotted series (the server downsamples with LTTB): plenty for a 1280 px plot
const SERIES_POINTS = 2000;
// keys that do not change the wpm α/β sweep (the sweep grid covers α and β itself)
const NOT_SWEEP = new Set(["alpha", "beta", "methods", "lasso_lambda", "lasso_train", "wind_window_s"]);
// the sweep is 21 × 11 cells (+ paper settings): cap its draws so it stays interactive
const SWEEP_MAX_DRAWS = 20;
// the loss sweep flies every method at many moments: 60 moments × ≤ 20 draws keeps it to a
// few seconds (the API allows instants × draws ≤ 100 000)
const LOSS_MAX_DRAWS = 20;
// moments of the loss sweep: the defaults table's (GET /api/presets -> defaults.loss_sweep_instants)
const FALLBACK_LOSS_INSTANTS = 60;

function section(title, id, caption, ...content) {
  return h("section", { class: "panel", id }, h("h2", {}, title), ...content, caption ? h("p", { class: "plot-caption" }, caption) : null);
}

export async function render(root, { id, params, signal }) {
  root.append(h("p", { class: "muted", id: "flight-loading" }, h("span", { class: "spinner" }), " Loading the flight…"));
  let row, series, presetsRaw, config;
  try {
    [row, series, presetsRaw, config] = await Promise.all([api.getFlight(id), api.getSeries(id, SERIES_POINTS, signal), api.getPresets(), getConfig()]);
  } catch (err) {
    if (isAbort(err) || signal.aborted) return;
    root.replaceChildren(h("p", {}, h("a", { href: "#/library" }, "← Library")), errorBox(err, "This flight could not be opened"));
    return;
  }
  if (signal.aborted) return;
  performance.mark("homewind:data");   // marks let the benchmark split the time
  const flight = row.flight && row.flight.id ? row.flight : row;
  const summary = row.summary || row.analysis || (row.forward ? row : null);
  const presetsInfo = normalisePresets(presetsRaw);
  applyServerDefaults(presetsRaw?.defaults);   // the one defaults table: the CLI, the API and the exports use it too
  const tableInstants = presetsRaw?.defaults?.loss_sweep_instants;
  const LOSS_INSTANTS = Number.isInteger(tableInstants) && tableInstants > 0 ? tableInstants : FALLBACK_LOSS_INSTANTS;
  const state = stateFromParams(params);
  writeParams(paramsFromState(state));
  // the base map: only when the server has a tile URL and this flight kept its position
  const home = flight.home || null;
  const mapOn = !!(config?.map && home);
  const noMapWhy = !config?.map ? null
    : flight.location_stripped ? "No base map for this flight: it was stored with strip_location, so its latitude and longitude were not kept (only local north/east metres)."
      : "No base map for this flight: the log has no GNSS position to place it on the map.";

  // --- page skeleton
  const status = h("div", { class: "status", id: "rescue-status", role: "status", "aria-live": "polite" });
  const sweepStatus = h("div", { class: "status", id: "sweep-status", role: "status", "aria-live": "polite" });
  const presetBanner = h("div", { class: "note", id: "preset-banner" });
  const resultsBox = h("div", { id: "results" }, h("p", { class: "muted" }, "Computing the first result…"));
  const el2d = h("div", { class: "plot tall", id: "route2d", role: "figure",
    "aria-label": mapOn ? "2D route on the base map" : "2D route: east and north of home" });
  const el3d = h("div", { class: "plot tall", id: "route3d", role: "figure", "aria-label": "3D route: east, north, up in metres" });
  const elTs = h("div", { class: "plot", id: "timeseries", role: "figure", "aria-label": "Time series" });
  const tsWrap = h("div", { class: "ts-wrap" }, elTs);   // positions the draggable loss-line handle
  const elCloud = h("div", { class: "plot tall", id: "cloud", role: "figure", "aria-label": "Landing points of every draw around home" });
  const elHeat = h("div", { class: "plot", id: "heatmap", role: "figure", "aria-label": "Median landing error over alpha and beta" });
  const elLine = h("div", { class: "plot", id: "sweep-line", role: "figure", "aria-label": "Median landing error along alpha plus beta equals one" });
  const elLoss = h("div", { class: "plot", id: "loss-sweep", role: "figure", hidden: true,
    "aria-label": "Median landing error of each method against the flight time at which GNSS is lost" });
  const lossStatus = h("div", { class: "status", id: "loss-sweep-status", role: "status", "aria-live": "polite" });
  const lossBox = h("div", { id: "loss-sweep-results" });   // the summary table, or the refusal
  // shown with the plot it explains
  const lossCaption = h("p", { class: "plot-caption", id: "loss-sweep-caption", hidden: true },
    `Each point: the median landing error if GNSS had been lost at that flight time. Red dashed line: the loss time used above; click a moment to fly from there. Black dotted: the distance from home at that moment (a method above it landed farther away than it started). Green dotted: ${thresholdLabel(20)}.`);
  const lossFloorNote = h("p", { class: "plot-caption", id: "loss-sweep-floor", hidden: true },
    unitsText(`Medians under ${FLOOR_M} m (landing exactly home, as the paper preset does) are drawn at ${FLOOR_M} m; the hover label gives the figure.`));
  let lastResult = null;
  const verdict = h("p", { class: "verdict", id: "verdict", "aria-live": "polite" });
  // the same answer in plain words, for a pilot who has not read the README
  const verdictPlain = h("p", { class: "verdict-plain", id: "verdict-plain" });
  // what the simulator had to assume for this log (no airflow -> no wind, fitted gusts…):
  // the CLI prints these notes; a pilot needs them to read the numbers
  const notesBox = h("div", { class: "note small", id: "scenario-notes", hidden: true });
  // 2D / 3D tabs: the 3D scene is drawn only while shown (WebGL is slow without a GPU and
  // would hold up the whole page on every update)
  const caption2d = mapOn
    ? h("p", { class: "plot-caption", id: "caption-2d" }, "On the base map. Grey: GNSS track (truth). Black: velocities integrated without GNSS. Coloured: each method's return (draw 0) and where it landed; small dots: every draw's landing; rings: each method's CEP50 around home (hover for its size; scale bar bottom left). ",
      h("span", { id: "map-attribution" }, `Map tiles: ${config.map.attribution || config.map.origin} (${config.map.origin}).`))
    : h("p", { class: "plot-caption", id: "caption-2d" }, "Seen from above. Grey: GNSS track (truth). Dotted: velocities integrated without GNSS. Coloured: each method's return (draw 0, true path); ◆ = where it landed.",
      noMapWhy ? h("span", { class: "note warn small", id: "no-map", style: "display:block; margin-top:6px" }, noMapWhy) : null);
  const caption3d = h("p", { class: "plot-caption", id: "caption-3d", hidden: true }, "Drag to rotate. Up = height above takeoff (stretched when the flight is much wider than high, so climbs stay visible).");
  el3d.hidden = true;
  let dirty3d = true;
  const tab = (key, text) => h("button", { type: "button", role: "tab", id: `tab-${key}`, class: "small", "aria-controls": `route${key}`,
    "aria-selected": String(state.route === key), onclick: () => showRoute(key, true) }, text);
  const tabs = h("div", { role: "tablist", "aria-label": "Route view", class: "toolbar" }, tab("2d", "Seen from above (2D)"), tab("3d", "3D"));
  async function showRoute(key, user) {
    state.route = key;
    for (const b of tabs.children) b.setAttribute("aria-selected", String(b.id === `tab-${key}`));
    el2d.hidden = key !== "2d";
    caption2d.hidden = key !== "2d";
    el3d.hidden = key !== "3d";
    caption3d.hidden = key !== "3d";
    if (user) writeParams(paramsFromState(state));
    if (key === "3d" && dirty3d) {
      dirty3d = false;
      await drawRoute3d(el3d, series, lastResult);
      bindHover(el3d, (pt) => (pt.data?.name === "Dead-reckoned track" ? pt.customdata : null), "route3d");
    } else if (window.Plotly) {
      window.Plotly.Plots.resize(key === "3d" ? el3d : el2d);
    }
  }
  let lastSweep = null;
  const sweepGrid = h("div", { class: "grid-2", hidden: true }, elHeat, elLine);   // shown with the first sweep
  let sweepWanted = false;

  const bundleBtn = h("button", { type: "button", id: "export-bundle", disabled: true,
    title: "The result on screen with what reproduces it (log hashes, request, scenario, version): `homewind replay` or POST /api/replay checks every number" }, "Result bundle (JSON)");
  bundleBtn.addEventListener("click", () => {
    if (!lastResult) return;
    // a replayable bundle: the bundle plus the result it vouches for
    const { bundle, ...result } = lastResult;
    download(`${flight.name || id}-rescue-bundle.json`, JSON.stringify({ ...bundle, result }, null, 2), "application/json");
  });

  const controls = buildControls({
    state, duration: flight.duration_s ?? series.t?.[series.t.length - 1], defaultLoss: series.loss_time_default_s,
    presetsInfo, onChange,
  });
  controls.setEnabled(false);   // until the forward plots are drawn

  root.replaceChildren(
    h("div", { class: "page-head" },
      h("div", {},
        h("p", { style: "margin:0" }, h("a", { href: "#/library" }, "← Library")),
        h("h1", { id: "flight-name" }, flight.name || id),
        h("p", { class: "muted", style: "margin:0", id: "flight-facts" }, [
          flight.local_start ? localWhen(flight.local_start, flight.timezone) : "time unknown",
          flight.aircraft, flight.dialect || "unknown dialect", `GNSS ${flight.has_gnss ? "yes" : "no"}`,
          `airflow ${flight.has_airflow ? "yes" : "no"}${flight.airflow_source ? ` (from the ${flight.airflow_source})` : ""}`,
        ].filter(Boolean).join(" · "))),
      h("div", { class: "toolbar", id: "exports", "aria-label": "Export" },
        ...["geojson", "kml"].map((fmt) => {
          const label = fmt === "kml" ? "KML" : "GeoJSON";
          return flight.has_gnss && !flight.location_stripped
            ? h("a", { class: "button", href: api.exportUrl(id, fmt), download: "", id: `export-${fmt}`,
              title: fmt === "kml" ? "GNSS track, dead-reckoned track and each method's return, for Google Earth" : "Forward and return routes as WGS-84 GeoJSON (RFC 7946)" }, label)
            : h("a", { class: "button", id: `export-${fmt}`, "aria-disabled": "true", style: "opacity:.5; pointer-events:none",
              title: `${label} needs latitude/longitude, which this flight does not have: use CSV` }, label);
        }),
        h("a", { class: "button", href: api.exportUrl(id, "csv"), download: "", id: "export-csv", title: "Forward and return routes, local north/east in metres" }, "CSV"),
        h("a", { class: "button", href: api.reportUrl(id), target: "_blank", rel: "noopener", id: "export-report" }, "HTML report"),
        bundleBtn),
      h("p", { class: "small muted", id: "export-note" }, "Exports and the report are computed for the settings on screen.")),
    h("div", { class: "layout-flight" },
      h("aside", {}, controls.element,
        // on a phone the settings sit below every plot: one tap back up to the answer
        h("p", { class: "narrow-only small", style: "margin:8px 0 0" },
          h("a", { href: "#verdict", id: "to-result", onclick: (e) => { e.preventDefault(); status.scrollIntoView({ block: "start" }); } }, "↑ Back to the result"))),
      h("div", { class: "stack" },
        h("div", { class: "toolbar", style: "justify-content:space-between" }, presetBanner, status,
          h("a", { href: "#controls", class: "small narrow-only", onclick: (e) => { e.preventDefault(); controls.element.scrollIntoView(); } }, "Settings ↓")),
        verdict,
        verdictPlain,
        notesBox,
        summaryCards(flight, summary),
        warningsBox(summary),
        h("div", { class: "grid-2" },
          h("section", { class: "panel", id: "route-panel" },
            h("div", { class: "toolbar", style: "justify-content:space-between" }, h("h2", { style: "margin:0" }, "Route"), tabs),
            el2d, el3d, caption2d, caption3d),
          section("Where the draws landed", "cloud-panel", "Each dot is one draw, relative to home. Solid circle: CEP50 (half the draws land inside); dotted: R95. Click a legend entry to hide a method.", elCloud)),
        section("Landing error per method", "results-panel", `Sorted by median landing error; the best row is green. e/D = error ÷ distance from home when GNSS was lost. “Finished” is not “arrived”: a retrace method always completes its plan, wherever it is; the ≤ ${[5, 10, 20].map((m) => thresholdLabel(m).split(" ")[0]).join(" / ")} ${lenUnit()} columns measure arriving. Hover a column or a method name for more.`, resultsBox),
        h("section", { class: "panel", id: "loss-sweep-panel" },
          h("div", { class: "toolbar", style: "justify-content:space-between" }, h("h2", { style: "margin:0" }, "Landing error vs moment of GNSS loss"), lossStatus),
          h("p", { class: "small muted" }, `Could the drone have come home whenever GNSS was lost, not only at the moment above? Every chosen method is flown home from ${LOSS_INSTANTS} moments spread over the part of the flight farther than ${thresholdLabel(20)} from home, at most ${LOSS_MAX_DRAWS} draws each.`),
          elLoss,
          lossCaption,
          lossFloorNote,
          lossBox),
        section("Flight data over time", "timeseries-panel", "Wind is the air mass's velocity over the ground (towards). Red dashed line: GNSS lost — drag it to move the loss time. Hover to mark the drone's position on the route; hovering the route marks its time here (black line).", tsWrap),
        h("section", { class: "panel", id: "sweep-panel" },
          h("div", { class: "toolbar", style: "justify-content:space-between" }, h("h2", { style: "margin:0" }, "Weighted Proportion Method: α and β"), sweepStatus),
          h("p", { class: "small muted" }, `Median landing error of wpm for every α, β (at most ${SWEEP_MAX_DRAWS} draws per cell). Circles: the paper's four settings. ×: your setting.`),
          flight.has_airflow ? null : h("p", { class: "note warn small" }, "This log has no anemometer data, so wpm has no airflow ratio to weigh: β changes (almost) nothing here."),
          sweepGrid))));

  // exports and the report carry the whole request on screen (request=<JSON>), so every setting travels
  const updateExports = () => {
    const body = requestFromState(state);
    for (const fmt of ["geojson", "kml", "csv"]) {
      const a = root.querySelector(`#export-${fmt}`);
      if (a.hasAttribute("href")) a.href = api.exportUrl(id, fmt, body);
    }
    root.querySelector("#export-report").href = api.reportUrl(id, body);
  };
  updateExports();

  const replayedReadings = () => {
    const base = presetsInfo.presets[state.preset === "custom" ? state.base : state.preset] || {};
    return (state.overrides.reading ?? base.reading) === "replayed";
  };
  const showPreset = () => {
    const n = Object.keys(state.overrides).length;
    const name = state.preset === "custom" ? `custom (from ${state.base})` : state.preset;
    presetBanner.replaceChildren(...[
      h("span", { class: `preset-badge ${state.preset}`, id: "active-preset" }, `Preset: ${name}${n ? ` + ${n} override${n > 1 ? "s" : ""}` : ""}`), " ",
      h("span", { class: "small" }, PRESET_TEXT[state.preset]),
      // the reading-order note is about replayed airflow readings (paper's protocol), not a sensor
      replayedReadings() || state.overrides.reading_order === "chronological"
        ? h("div", { class: "small muted", style: "margin-top:4px" }, CHRONO_NOTE) : null].filter(Boolean));
  };
  showPreset();

  const setBusy = (el, text) => { el.className = "status busy"; el.replaceChildren(h("span", { class: "spinner", "aria-hidden": "true" }), text); };
  const setDone = (el, text) => { el.className = "status"; el.replaceChildren(text); };

  // --- the time cursor: a moment hovered in one plot is marked in the others
  let cursorBusy = false;
  let cursorNext = null;
  async function setCursor(t, source) {
    if (cursorBusy) { cursorNext = [t, source]; return; }   // coalesce: only the latest moment matters
    cursorBusy = true;
    try {
      const jobs = [];
      if (source !== "route") jobs.push(mapOn ? setMapCursor(el2d, series, t, home) : setRouteCursor(el2d, series, t));
      if (!el3d.hidden && !dirty3d && source !== "route3d") jobs.push(setRoute3dCursor(el3d, series, t));
      else el3d.dataset.cursorTime = t === null ? "" : String(t);   // drawn with it when the tab opens
      if (source !== "timeseries") jobs.push(setTimeCursor(elTs, t));
      if (lastLoss && source !== "loss") jobs.push(setLossSweepCursor(elLoss, t));
      await Promise.all(jobs);
      root.dataset.cursorTime = t === null ? "" : String(t);
    } finally {
      cursorBusy = false;
    }
    // one frame later the browser has painted it: what the benchmark times
    requestAnimationFrame(() => document.dispatchEvent(new CustomEvent("homewind:cursor", { detail: { t, source } })));
    if (cursorNext) {
      const [nt, ns] = cursorNext;
      cursorNext = null;
      setCursor(nt, ns);
    }
  }
  function bindHover(el, timeOf, source) {
    if (el.dataset.hoverBound || typeof el.on !== "function") return;
    el.dataset.hoverBound = "true";
    el.on("plotly_hover", (ev) => {
      const pt = ev?.points?.[0];
      const t = pt ? timeOf(pt) : null;
      if (Number.isFinite(t)) setCursor(t, source);
    });
  }
  const forwardTime = (pt) => (["GNSS track (truth)", "Dead-reckoned track"].includes(pt.data?.name) ? pt.customdata : null);
  const drawRoute = async (result) => {
    if (mapOn) await drawRouteMap(el2d, series, result, { home, map: config.map });
    else await drawRoute2d(el2d, series, result);
    bindHover(el2d, forwardTime, "route");
  };

  // --- plots that do not depend on the rescue
  // routes first: they are on the first screen, the time series is below the fold
  await drawRoute(null);
  if (state.route === "3d") await showRoute("3d", false);
  performance.mark("homewind:routes");
  await drawTimeseries(elTs, series, state.loss_time_s ?? series.loss_time_default_s);
  if (signal.aborted) return;
  bindHover(elTs, (pt) => pt.x, "timeseries");
  // the loss line is a handle too: dragging it sets the loss time (slider, URL and result follow)
  attachLossDrag(tsWrap, elTs, {
    duration: flight.duration_s ?? series.t[series.t.length - 1],
    onDrop: (t) => controls.setLossTime(t),
    signal,
  }).place();
  // interactive now: the forward plots are drawn and the controls work; the first result
  // follows (a change before it arrives simply aborts it and asks again)
  controls.setEnabled(true);
  root.dataset.interactive = "true";
  performance.mark("homewind:interactive");

  // --- rescue
  let rescueCtl = null;
  let rescueSeq = 0;
  async function runRescue() {
    if (rescueCtl) rescueCtl.abort();
    const ctl = new AbortController();
    rescueCtl = ctl;
    const seq = ++rescueSeq;
    const body = requestFromState(state);
    if (!body.methods.length) {
      await showNoResult("Choose at least one method.", null);
      return;
    }
    const t0 = performance.now();
    setBusy(status, `Computing ${body.methods.length} method${body.methods.length > 1 ? "s" : ""} × ${body.draws} draws…`);
    status.dataset.busy = "true";
    resultsBox.style.opacity = "0.55";
    signal.addEventListener("abort", () => ctl.abort(), { once: true });
    try {
      const result = await api.rescue(id, body, ctl.signal);
      if (ctl.signal.aborted || signal.aborted) return;
      lastResult = result;
      bundleBtn.disabled = false;
      controls.markInvalid(null);
      resultsBox.replaceChildren(resultsTable(result.results));
      verdict.replaceChildren(...verdictLine(result));
      verdictPlain.textContent = plainVerdict(result);
      showNotes(result);
      controls.showResolved(result.scenario);
      resultsBox.style.opacity = "1";
      await Promise.all([
        drawRoute(result), drawCloud(elCloud, result),
        state.route === "3d" ? drawRoute3d(el3d, series, result) : ((dirty3d = true), null),
        drawTimeseries(elTs, series, result.loss.time_s),
      ]);
      if (ctl.signal.aborted || signal.aborted) return;
      performance.mark("homewind:result");
      status.dataset.busy = "false";
      status.dataset.seq = String(seq);
      status.dataset.request = JSON.stringify(body);   // what produced the plots on screen
      setDone(status, `Updated in ${((performance.now() - t0) / 1000).toFixed(1)} s. GNSS lost at t0 = ${result.loss.time_s.toFixed(0)} s, ${fmtDistance(result.loss.distance_m, 0)} from home.`);
      root.dataset.ready = "true";
    } catch (err) {
      if (isAbort(err) || ctl.signal.aborted || signal.aborted) return;
      await showNoResult(null, err);
    }
  }

  /**
   * No result for the current settings (refused, or nothing to compute): take the previous
   * result's routes, landing cloud, verdict and notes off the page so nobody reads them as
   * the answer to these settings, and point at the control at fault.
   */
  async function showNoResult(message, err) {
    lastResult = null;
    bundleBtn.disabled = true;
    status.dataset.busy = "false";
    delete status.dataset.request;
    resultsBox.style.opacity = "1";
    notesBox.hidden = true;
    const labels = controls.markInvalid(err ? err.field : null);
    if (err) {
      status.className = "status failed";
      status.replaceChildren("Request failed: no result for these settings");
      const box = errorBox(err, "The rescue could not be computed");
      if (labels.length) box.append(h("p", { class: "small", id: "error-controls" }, `Check the setting${labels.length > 1 ? "s" : ""}: ${labels.join(", ")} (outlined in red).`));
      resultsBox.replaceChildren(box);
      verdict.replaceChildren("No result for these settings: see the message under “Landing error per method”.");
    } else {
      setDone(status, message);
      resultsBox.replaceChildren(h("p", { class: "muted" }, message));
      verdict.replaceChildren(message);
    }
    const seq = rescueSeq;   // a newer request owns the plots once it starts
    if (window.Plotly) window.Plotly.purge(elCloud);
    elCloud.replaceChildren(h("p", { class: "muted plot-empty" }, "No landings to show for these settings."));
    elCloud.dataset.rendered = "false";
    dirty3d = true;
    verdictPlain.textContent = "";
    await drawRoute(null);
    if (seq === rescueSeq && state.route === "3d") { dirty3d = false; await drawRoute3d(el3d, series, null); }
    root.dataset.ready = "true";
  }

  function showNotes(result) {
    const sc = result.scenario || {};
    const items = [];
    // which wind the return met and why: the first thing to know before trusting a figure
    if (sc.wind_source_reason) items.push(h("li", { "data-testid": "note-wind" }, h("strong", {}, "Return wind: "), unitsText(sc.wind_source_reason)));
    const rf = result.loss?.recorded_fraction;
    if (rf !== null && rf !== undefined) {
      items.push(h("li", { "data-testid": "note-recorded" }, h("strong", {}, "Recorded wind: "),
        `covers ${pct(rf)} of the return. It is the wind where the logged drone was at each moment; the distance between it and the returning drone is ignored.`));
    }
    if (sc.u_max !== null && sc.u_max !== undefined) {
      const why = sc.u_max_source;   // a sentence: rated, demonstrated, or set by the preset / an override
      items.push(h("li", { "data-testid": "note-umax" }, h("strong", {}, "Top air speed: "), `${fmtSpeed(sc.u_max, 1)}${why ? ` — ${unitsText(why)}` : ""}`));
    }
    if (sc.vertical_rates_source) items.push(h("li", { "data-testid": "note-vertical" }, h("strong", {}, "Climb and descent: "), unitsText(sc.vertical_rates_source)));
    if (flight.has_airflow && Number.isFinite(sc.k_true) && Number.isFinite(sc.calibration_k)) {
      items.push(h("li", { "data-testid": "note-k" }, h("strong", {}, "Airflow calibration: "),
        `true k ${num(sc.k_true, 3)}, the drone believes ${num(sc.calibration_k, 3)}`
        + (sc.sigma_k ? `, then off by ${pct(sc.sigma_k)} (1σ) in each draw` : "")));
    }
    for (const n of sc.notes || []) items.push(h("li", {}, unitsText(n)));
    notesBox.hidden = !items.length;
    notesBox.replaceChildren(h("strong", {}, "What the simulation assumed for this log"),
      h("ul", { style: "margin:4px 0 0; padding-left:20px" }, items));
  }

  // --- sweep
  let sweepCtl = null;
  async function runSweep() {
    if (sweepCtl) sweepCtl.abort();
    const ctl = new AbortController();
    sweepCtl = ctl;
    signal.addEventListener("abort", () => ctl.abort(), { once: true });
    const body = requestFromState(state);
    body.draws = Math.min(body.draws, SWEEP_MAX_DRAWS);
    body.methods = ["wpm"];
    setBusy(sweepStatus, "Computing the α/β sweep…");
    try {
      const sw = await api.sweep(id, body, ctl.signal);
      if (ctl.signal.aborted || signal.aborted) return;
      lastSweep = sw;
      sweepGrid.hidden = false;
      elHeat.querySelector(".note.error")?.remove();   // a previous failure's message
      await Promise.all([drawHeatmap(elHeat, sw, state), drawLine(elLine, sw)]);
      setDone(sweepStatus, `${sw.alphas.length} × ${sw.betas.length} cells, ${body.draws} draws each`);
    } catch (err) {
      if (isAbort(err) || ctl.signal.aborted || signal.aborted) return;
      sweepStatus.className = "status failed";
      sweepStatus.replaceChildren("Sweep failed");
      sweepGrid.hidden = false;
      elHeat.replaceChildren(errorBox(err, "The α/β sweep could not be computed"));
    }
  }

  // --- loss sweep: every method at many loss moments; the loss time itself is not part of the
  // request (the sweep covers every moment), so moving it only moves the marker
  let lossCtl = null;
  let lossKey = null;      // the request on screen or in flight: an unchanged request is not re-sent
  let lastLoss = null;
  let lossWanted = false;
  const currentLossTime = () => state.loss_time_s ?? series.loss_time_default_s;
  function pickLossTime(t) {
    // the instants sit on the 0.2 s return grid (22.400000000000002): a tenth of a second is exact enough
    controls.setLossTime(Math.round(t * 10) / 10);
  }
  let lossText = "";       // the status of the sweep on screen, restored if a change is undone
  function lossBody() {
    const body = requestFromState(state);
    delete body.loss_time_s;
    body.draws = Math.min(body.draws, LOSS_MAX_DRAWS);
    body.instants = LOSS_INSTANTS;
    return body;
  }
  async function runLossSweep() {
    const body = lossBody();
    const key = JSON.stringify(body);
    if (key === lossKey) {
      // the settings came back to what is on screen (or in flight) before the debounce ran
      if (!lossCtl && lossStatus.dataset.busy === "true") {
        lossStatus.dataset.busy = "false";
        lossBox.style.opacity = "1";
        setDone(lossStatus, lossText);
      }
      return;
    }
    if (lossCtl) lossCtl.abort();
    lossKey = key;
    if (!body.methods.length) {
      lossCtl = null;
      lastLoss = null;
      if (window.Plotly) window.Plotly.purge(elLoss);
      elLoss.hidden = true;
      lossCaption.hidden = true;
      elLoss.dataset.rendered = "false";
      lossBox.replaceChildren();
      lossStatus.dataset.busy = "false";
      lossText = "Choose at least one method.";
      setDone(lossStatus, lossText);
      return;
    }
    const ctl = new AbortController();
    lossCtl = ctl;
    signal.addEventListener("abort", () => ctl.abort(), { once: true });
    lossStatus.dataset.busy = "true";
    setBusy(lossStatus, `Flying ${body.methods.length} method${body.methods.length > 1 ? "s" : ""} home from ${LOSS_INSTANTS} moments…`);
    lossBox.style.opacity = "0.55";
    try {
      const res = await api.lossSweep(id, body, ctl.signal);
      if (ctl.signal.aborted || signal.aborted) return;
      lastLoss = res.loss_sweep;
      elLoss.hidden = false;
      lossCaption.hidden = false;
      elLoss.dataset.cursorTime = root.dataset.cursorTime || "";
      await drawLossSweep(elLoss, lastLoss, currentLossTime(), pickLossTime);
      if (ctl.signal.aborted || signal.aborted) return;
      bindHover(elLoss, (pt) => pt.x, "loss");
      lossFloorNote.hidden = elLoss.dataset.floored !== "true";
      lossBox.style.opacity = "1";
      lossBox.replaceChildren(h("h3", {}, "Over every moment"), sweepSummaryTable(lastLoss.summary));
      lossCtl = null;
      lossStatus.dataset.busy = "false";
      lossStatus.dataset.request = key;
      lossText = lossStatusText(res, body);
      setDone(lossStatus, lossText);
    } catch (err) {
      if (isAbort(err) || ctl.signal.aborted || signal.aborted) return;
      lossCtl = null;
      lastLoss = null;
      lossText = "Loss sweep failed";
      if (window.Plotly) window.Plotly.purge(elLoss);
      elLoss.hidden = true;
      lossCaption.hidden = true;
      elLoss.dataset.rendered = "false";
      lossFloorNote.hidden = true;
      lossBox.style.opacity = "1";
      lossStatus.dataset.busy = "false";
      delete lossStatus.dataset.request;
      lossStatus.className = "status failed";
      lossStatus.replaceChildren("Loss sweep failed");
      lossBox.replaceChildren(errorBox(err, "The loss sweep could not be computed"));
    }
  }
  function lossStatusText(res, body) {
    const ls = res.loss_sweep;
    const done = ls.instants.filter((i) => !i.error).length;
    const parts = [`${done} moments × ${body.draws} draws`];
    // the return wind can differ between moments (too little log left after a late loss)
    const sources = Object.entries(res.scenario?.wind_sources || {});
    if (sources.length > 1) parts.push(`return wind: ${sources.sort((a, b) => b[1] - a[1]).map(([src, n], k) => `${src} at ${n}${k ? " (shaded)" : " moments"}`).join(", ")}`);
    else if (sources.length === 1) parts.push(`return wind: ${sources[0][0]}`);
    const failed = ls.instants.filter((i) => i.error);
    if (failed.length) parts.push(`${failed.length} moment${failed.length > 1 ? "s" : ""} not flown: ${failed[0].error.message}`);
    return parts.join(" · ");
  }

  const rescueSoon = debounce(runRescue, DEBOUNCE_MS);
  const sweepSoon = debounce(runSweep, DEBOUNCE_MS);
  const lossSoon = debounce(runLossSweep, DEBOUNCE_MS);
  function onChange(s, key) {
    writeParams(paramsFromState(s));
    showPreset();
    updateExports();
    // mark the result stale at once, not after the debounce, so nobody reads an old table as new:
    // the page is not ready until the result of these settings is drawn (runRescue or
    // showNoResult raise the flag again), and a request still in flight for the previous
    // settings is dropped now, so it cannot land and look like the answer to these
    root.dataset.ready = "false";
    if (rescueCtl) rescueCtl.abort();
    status.dataset.busy = "true";
    setBusy(status, "Settings changed; recomputing…");
    resultsBox.style.opacity = "0.55";
    rescueSoon();
    if (key === "loss_time_s") {
      if (lastLoss) moveLossMarker(elLoss, currentLossTime());
      if (Number(elTs.dataset.lossTime) !== currentLossTime()) moveLossLine(elTs, currentLossTime());
    } else if (lossWanted && JSON.stringify(lossBody()) !== lossKey) {
      // stale at once, like the table: the lines on screen no longer answer these settings
      lossStatus.dataset.busy = "true";
      setBusy(lossStatus, "Settings changed; recomputing…");
      lossBox.style.opacity = "0.55";
      lossSoon();
    }
    if (!NOT_SWEEP.has(key) && sweepWanted) sweepSoon();
    else if ((key === "alpha" || key === "beta") && lastSweep) drawHeatmap(elHeat, lastSweep, state);
  }

  // The sweep is the heaviest request (hundreds of wpm runs): compute it only once its panel
  // is (nearly) on screen, so opening a flight does not queue work nobody looks at.
  const sweepPanel = root.querySelector("#sweep-panel");
  const observer = new IntersectionObserver((entries) => {
    if (entries.some((e) => e.isIntersecting)) {
      observer.disconnect();
      sweepWanted = true;
      sweepSoon.flush();
    }
  }, { rootMargin: "200px" });
  observer.observe(sweepPanel);
  signal.addEventListener("abort", () => observer.disconnect(), { once: true });
  setDone(sweepStatus, "computed when you scroll here");

  // the loss sweep is as heavy (every method × 60 moments): the same lazy start
  const lossObserver = new IntersectionObserver((entries) => {
    if (entries.some((e) => e.isIntersecting)) {
      lossObserver.disconnect();
      lossWanted = true;
      lossSoon.flush();
    }
  }, { rootMargin: "200px" });
  lossObserver.observe(root.querySelector("#loss-sweep-panel"));
  signal.addEventListener("abort", () => lossObserver.disconnect(), { once: true });
  lossStatus.dataset.busy = "false";
  setDone(lossStatus, "computed when you scroll here");

  await runRescue();
}
