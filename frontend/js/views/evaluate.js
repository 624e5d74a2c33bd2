// Evaluate view: pick flights, methods and a preset; the server runs every method on every
// flight (lasso trained leave-one-flight-out on the library) and we show the per-flight
// results and the pooled leaderboard. CSV export is built in the browser. Optionally every
// flight is flown from many moments of GNSS loss (a loss sweep) instead of its farthest point.
// Each flight's stored analyze summary says what its checks found (issue 10): flights with
// warnings are marked, flights the checks reject (velocities that do not match GNSS) are left
// out of the run unless asked for, and the results say which and why.

import * as api from "../api.js";
import { writeParams } from "../state.js";
import { h, errorBox, download, toCsv, isAbort, METHODS, METHOD_IDS, duration } from "../util.js";
import { PRESET_TEXT, PRESETS } from "../controls.js";
import { pooledTable, resultsTable, sweepSummaryTable } from "../table.js";
import { thresholdLabel, unitsText } from "../units.js";

// moments per flight of the loss-sweep option: the defaults table's (GET /api/presets ->
// defaults.loss_sweep_instants, 60 like the CLI and the API); the API allows 1..500 with
// moments × draws ≤ 100 000
const MAX_INSTANTS = 500;

/** The state in the link; keys it leaves out take the server's defaults table (GET /api/presets). */
function readState(params, defaults) {
  const list = (k) => (params.get(k) ? params.get(k).split(",").filter(Boolean) : null);
  // a garbled link ("draws=abc") gets the default, not NaN
  const number = (k, fallback) => {
    const v = params.get(k) === null || params.get(k) === "" ? NaN : Number(params.get(k));
    return Number.isFinite(v) ? v : fallback;
  };
  return {
    flights: list("flights"),
    methods: (list("methods") || METHOD_IDS).filter((m) => METHOD_IDS.includes(m)),
    preset: PRESETS.includes(params.get("preset")) ? params.get("preset") : defaults.preset,
    draws: Math.max(1, Math.min(2000, Math.round(number("draws", defaults.draws)))),
    seed: Math.round(number("seed", defaults.seed)),
    lasso_train: ["self", "library"].includes(params.get("lasso_train")) ? params.get("lasso_train") : defaults.lasso_train,
    // loss_sweep=<moments> in the link turns the option on; absent = the farthest point only
    lossSweep: params.has("loss_sweep"),
    includeRejected: params.get("include_rejected") === "1",
    instants: Math.max(1, Math.min(MAX_INSTANTS, Math.round(number("loss_sweep", defaults.instants)))),
    run: params.get("run") === "1",
  };
}

function writeState(s) {
  const p = new URLSearchParams();
  p.set("flights", s.flights.join(","));
  p.set("methods", s.methods.join(","));
  p.set("preset", s.preset);
  p.set("draws", String(s.draws));
  p.set("seed", String(s.seed));
  p.set("lasso_train", s.lasso_train);
  if (s.lossSweep) p.set("loss_sweep", String(s.instants));
  if (s.includeRejected) p.set("include_rejected", "1");
  if (s.run) p.set("run", "1");
  writeParams(p);
}

function csvOf(result, names) {
  const rows = [["scope", "flight", "method", "median_error_m", "mean_error_m", "p95_error_m", "max_error_m",
    "e_over_d_median", "e_over_d_p90", "success_5m", "success_10m", "success_20m", "finished_rate",
    "share_within_20m", "instants", "leave_one_flight_out"]];
  // a loss sweep's per-flight rows are summaries over the moments (median_error_m, no draws'
  // spread): the columns they lack stay empty rather than inventing figures
  const line = (scope, flight, r) => rows.push([scope, flight, r.method, r.landing_error_m?.median ?? r.median_error_m,
    r.landing_error_m?.mean, r.landing_error_m?.p95, r.landing_error_m?.max, r.e_over_d_median, r.e_over_d_p90,
    r.success_rate?.["5m"], r.success_rate?.["10m"], r.success_rate?.["20m"], r.finished_rate,
    r.share_within_20m, r.instants, r.leave_one_flight_out ?? ""]);
  for (const r of result.pooled) line("pooled", "", r);
  for (const f of result.flights) for (const r of f.results) line("flight", names[f.flight_id] || f.flight, r);
  return toCsv(rows);
}

/** What a flight's stored checks say: rejected (with the reasons), or its warnings. */
function checkInfo(summary) {
  const checks = summary?.checks || {};
  return { rejected: checks.verdict === "reject", reasons: (checks.reasons || []).map(unitsText),
    warnings: (summary?.flight?.warnings || []).map(unitsText) };
}

/** A small mark beside a flight's name: rejected by the checks, or how many warnings it has. */
function checkBadge(info) {
  if (!info) return null;
  const style = "margin-left:6px; padding:0 6px; border-radius:8px; font-size:0.75rem; white-space:nowrap";
  if (info.rejected) {
    return h("span", { "data-testid": "eval-rejected", title: info.reasons.join("\n"),
      style: `${style}; background:var(--bad-soft); color:var(--bad)` }, "rejected by the checks");
  }
  if (!info.warnings.length) return null;
  return h("span", { "data-testid": "eval-warned", title: info.warnings.join("\n"),
    style: `${style}; background:var(--warn-soft)` }, `⚠ ${info.warnings.length} warning${info.warnings.length > 1 ? "s" : ""}`);
}

/** The flights left out of a run because the checks reject them, each with why ([] when none). */
function leftOutNote(ids, names, verdicts) {
  if (!ids.length) return [];
  return [h("div", { class: "note warn", id: "eval-left-out" },
    h("strong", {}, `Left out of the evaluation: ${ids.length} flight${ids.length > 1 ? "s" : ""} the checks reject`),
    h("ul", { style: "margin:4px 0 0; padding-left:20px" }, ids.map((id) => h("li", {}, `${names[id]}: ${verdicts[id].reasons.join("; ")}`))),
    h("p", { class: "small muted", style: "margin:4px 0 0" }, "Their logged velocities do not match their GNSS track, so a return flown on them says nothing about the methods. Tick “Include flights the checks reject” to fly them anyway."))];
}

// Until (or unless) GET /api/presets answers: the server's values (service/rescue.py DEFAULTS and
// EVALUATE_DEFAULTS), so a link without draws/seed asks for what the CLI and the API would use.
const FALLBACK_DEFAULTS = { preset: "physical", draws: 100, seed: 0, lasso_train: "library", instants: 60 };

function serverDefaults(table) {
  const req = table?.request || {};
  const out = { ...FALLBACK_DEFAULTS };
  if (PRESETS.includes(req.preset)) out.preset = req.preset;
  if (Number.isFinite(req.draws)) out.draws = req.draws;
  if (Number.isFinite(req.seed)) out.seed = req.seed;
  const train = table?.evaluate?.lasso_train;
  if (train === "self" || train === "library") out.lasso_train = train;
  const instants = table?.loss_sweep_instants;
  if (Number.isInteger(instants) && instants >= 1 && instants <= MAX_INSTANTS) out.instants = instants;
  return out;
}

export async function render(root, { params, signal }) {
  const table = await api.getPresets().then((p) => p?.defaults).catch(() => null);
  if (signal.aborted) return;
  const defaults = serverDefaults(table);
  const s = readState(params, defaults);
  root.append(h("div", { class: "page-head" }, h("div", {}, h("h1", {}, "Evaluate methods over flights"),
    h("p", { class: "muted", style: "margin:0" }, "Every chosen method flies home from every chosen flight; the leaderboard pools all draws. LASSO trained on “the library” never sees the flight it is scored on (leave-one-flight-out)."))));
  let rows;
  try {
    rows = await api.listFlights();
  } catch (err) {
    if (signal.aborted) return;
    root.append(errorBox(err, "Could not list the flights"));
    return;
  }
  if (signal.aborted) return;
  rows = Array.isArray(rows) ? rows : rows.flights || [];
  const names = Object.fromEntries(rows.map((r) => [r.id, r.name]));
  // what the checks said about each flight (a summary that cannot be fetched counts as unchecked)
  const summaries = await Promise.all(rows.map((r) => api.getFlight(r.id).then((x) => x.summary).catch(() => null)));
  if (signal.aborted) return;
  const verdicts = Object.fromEntries(rows.map((r, i) => [r.id, checkInfo(summaries[i])]));
  if (!s.flights) s.flights = rows.map((r) => r.id);
  s.flights = s.flights.filter((f) => f in names);

  // align-self: the list is short, the settings column beside it long; no tall empty box
  const flightBoxes = h("fieldset", { class: "checks", id: "eval-flights", style: "align-self:start" }, h("legend", {}, "Flights"),
    rows.length ? rows.map((r) => h("label", { for: `ef-${r.id}` },
      h("input", { type: "checkbox", id: `ef-${r.id}`, value: r.id, checked: s.flights.includes(r.id) }),
      r.name, h("span", { class: "muted small" }, ` — ${duration(r.duration_s)}, airflow ${r.has_airflow ? "yes" : "no"}${r.sample ? ", sample" : ""}`),
      checkBadge(verdicts[r.id])))
      : h("p", { class: "muted" }, "The library is empty: upload a flight first."));
  const methodBoxes = h("fieldset", { class: "checks", id: "eval-methods" }, h("legend", {}, "Methods"),
    METHODS.map((m) => h("label", { for: `em-${m.id}`, title: m.help },
      h("input", { type: "checkbox", id: `em-${m.id}`, value: m.id, checked: s.methods.includes(m.id) }),
      h("span", { class: "swatch", style: `background:${m.color}` }), m.label)));
  const presetSel = h("select", { id: "eval-preset" }, PRESETS.map((p) => h("option", { value: p, selected: s.preset === p }, p)));
  const presetText = h("p", { class: "small", id: "eval-preset-explain" }, PRESET_TEXT[s.preset]);
  const drawsIn = h("input", { type: "number", id: "eval-draws", min: 1, max: 2000, step: 1, value: s.draws });
  const seedIn = h("input", { type: "number", id: "eval-seed", min: 0, step: 1, value: s.seed });
  const trainSel = h("select", { id: "eval-train" }, [["library", "the other flights (leave-one-flight-out)"], ["self", "each flight's own forward phase"]]
    .map(([v, t]) => h("option", { value: v, selected: s.lasso_train === v }, t)));
  const includeBox = h("input", { type: "checkbox", id: "eval-include-rejected", checked: s.includeRejected });
  const sweepBox = h("input", { type: "checkbox", id: "eval-loss-sweep", checked: s.lossSweep });
  const sweepText = h("span", { id: "eval-loss-sweep-text" });
  const instantsIn = h("input", { type: "number", id: "eval-instants", min: 1, max: MAX_INSTANTS, step: 1, value: s.instants, disabled: !s.lossSweep });
  const showSweepText = () => { sweepText.textContent = `Every moment of each flight (loss sweep, ${s.instants} moments)`; };
  showSweepText();
  const runBtn = h("button", { type: "submit", class: "primary", id: "eval-run" }, "Run evaluation");
  const csvBtn = h("button", { type: "button", id: "eval-csv", disabled: true }, "Export CSV");
  const status = h("div", { class: "status", id: "eval-status", role: "status", "aria-live": "polite" });
  const out = h("div", { id: "eval-results", class: "stack" });
  let last = null;

  const collect = () => {
    s.flights = [...flightBoxes.querySelectorAll("input:checked")].map((i) => i.value);
    s.methods = [...methodBoxes.querySelectorAll("input:checked")].map((i) => i.value);
    s.preset = presetSel.value;
    s.draws = Math.max(1, Math.min(2000, Math.round(Number(drawsIn.value) || 1)));
    s.seed = Math.round(Number(seedIn.value) || 0);
    s.lasso_train = trainSel.value;
    s.lossSweep = sweepBox.checked;
    s.includeRejected = includeBox.checked;
    s.instants = Math.max(1, Math.min(MAX_INSTANTS, Math.round(Number(instantsIn.value) || defaults.instants)));
    instantsIn.disabled = !s.lossSweep;
    showSweepText();
    presetText.textContent = PRESET_TEXT[s.preset];
    writeState(s);
  };

  const form = h("form", { class: "panel", id: "eval-form" },
    h("div", { class: "grid-2" }, h("div", {}, flightBoxes,
      h("label", { for: "eval-include-rejected", class: "small", style: "font-weight:400" }, includeBox,
        " Include flights the checks reject (their velocities do not match GNSS)")), h("div", {}, methodBoxes,
      h("label", { for: "eval-preset" }, "Simulation preset"), presetSel, presetText,
      h("div", { class: "row" }, h("div", {}, h("label", { for: "eval-draws" }, "Draws per flight"), drawsIn),
        h("div", {}, h("label", { for: "eval-seed" }, "Seed"), seedIn)),
      h("label", { for: "eval-train" }, "LASSO trained on"), trainSel,
      h("fieldset", { class: "checks", id: "eval-loss-sweep-box" }, h("legend", {}, "Moment of GNSS loss"),
        h("label", { for: "eval-loss-sweep" }, sweepBox, sweepText),
        h("p", { class: "small muted", style: "margin:2px 0 6px" },
          `Off: each flight loses GNSS at its farthest point from home. On: at many moments spread over the part farther than ${thresholdLabel(20)} from home, and the leaderboard adds e/D over every moment — the honest answer to “could it have come home?”.`),
        h("div", { style: "max-width:180px" }, h("label", { for: "eval-instants" }, "Moments per flight"), instantsIn)))),
    h("div", { class: "toolbar", style: "margin-top:12px" }, runBtn, csvBtn, status));
  form.addEventListener("change", collect);

  // one flight's section: its table (per method, or per method over the moments of a loss
  // sweep) and what the simulation assumed for it
  function flightResult(f, swept) {
    const tableId = `eval-table-${f.flight_id || f.flight}`;
    const times = (f.instants || []).filter((i) => !i.error).map((i) => i.time_s);
    return [
      swept
        ? h("p", { class: "small muted" }, times.length
          ? `GNSS lost at ${times.length} moments from ${times[0].toFixed(0)} s to ${times[times.length - 1].toFixed(0)} s; figures over every moment.`
          : "No moment of this flight could be flown.")
        : h("p", { class: "small muted" }, `GNSS lost at ${(f.loss_time_s ?? 0).toFixed(0)} s, ${(f.distance_m ?? 0).toFixed(0)} m from home.`),
      swept ? sweepSummaryTable(f.results, { id: tableId }) : resultsTable(f.results, { id: tableId }),
      f.notes?.length ? h("ul", { class: "small muted", style: "margin:6px 0 0; padding-left:20px" }, f.notes.map((n) => h("li", {}, unitsText(n)))) : null,
    ];
  }

  let ctl = null;
  async function run() {
    collect();
    const leftOut = s.includeRejected ? [] : s.flights.filter((id) => verdicts[id].rejected);
    const flown = s.flights.filter((id) => !leftOut.includes(id));
    if (!flown.length || !s.methods.length) {
      status.className = "status failed";
      status.textContent = leftOut.length && s.methods.length
        ? "Every chosen flight is rejected by the checks: tick “Include flights the checks reject” to fly them anyway."
        : "Choose at least one flight and one method.";
      out.replaceChildren(...leftOutNote(leftOut, names, verdicts));
      return;
    }
    s.run = true;
    writeState(s);
    if (ctl) ctl.abort();
    ctl = new AbortController();
    const mine = ctl;
    signal.addEventListener("abort", () => mine.abort(), { once: true });
    runBtn.disabled = true;
    status.className = "status busy";
    status.replaceChildren(h("span", { class: "spinner", "aria-hidden": "true" }), ` Flying ${s.methods.length} methods home from ${flown.length} flights…`);
    const t0 = performance.now();
    try {
      last = await api.evaluate({ flight_ids: flown, methods: s.methods, preset: s.preset, draws: s.draws, seed: s.seed,
        lasso_train: s.lasso_train, loss_sweep: s.lossSweep ? s.instants : null }, mine.signal);
      const swept = s.lossSweep;   // what this result is, whatever the form says by now
      if (mine.signal.aborted) return;
      csvBtn.disabled = false;
      status.className = "status";
      status.textContent = `Done in ${((performance.now() - t0) / 1000).toFixed(1)} s.`;
      out.replaceChildren(
        ...leftOutNote(leftOut, names, verdicts),
        h("section", { class: "panel", id: "leaderboard" }, h("h2", {}, "Leaderboard (all flights pooled)"),
          h("p", { class: "small muted", id: "leaderboard-caption" }, swept
            ? `Preset ${s.preset}; every flight flown from ${s.instants} moments of GNSS loss, ${s.draws} draws each; ranked by median landing error over every draw. e/D = landing error ÷ distance from home at the loss, comparable across flights.`
            : `Preset ${s.preset}; ${s.draws} draws per flight, GNSS lost at each flight's farthest point; ranked by median landing error. e/D = landing error ÷ distance from home at the loss.`),
          pooledTable(last.pooled, { lossSweep: swept })),
        ...last.flights.map((f) => h("section", { class: "panel flight-result" },
          h("h2", {}, names[f.flight_id] || f.flight, checkBadge(verdicts[f.flight_id])),
          // a flight the engine cannot fly (e.g. too short to cut GNSS in) is skipped, not fatal
          f.error
            ? h("p", { class: "note warn", "data-testid": "eval-skipped" }, `Skipped, not in the leaderboard: ${f.error.message}`)
            : flightResult(f, swept))));
      root.dataset.ready = "true";
    } catch (err) {
      if (isAbort(err) || mine.signal.aborted) return;
      status.className = "status failed";
      status.textContent = "Evaluation failed";
      const box = errorBox(err, "The evaluation could not be run");
      // the server skips flights it cannot fly; a 422 means none of them could be flown
      if (err.status === 422 && s.flights.length > 1) {
        box.append(h("p", { class: "small", id: "eval-error-hint" },
          "None of the chosen flights could be flown home (the message names each). Flights of a few seconds (0:00 in the list) are the usual cause."));
      }
      out.replaceChildren(box);
    } finally {
      runBtn.disabled = false;
    }
  }
  form.addEventListener("submit", (ev) => { ev.preventDefault(); run(); });
  csvBtn.addEventListener("click", () => last && download("homewind-evaluation.csv", csvOf(last, names), "text/csv"));

  root.append(h("div", { class: "stack" }, form, out));
  root.dataset.ready = "true";
  if (s.run) run();
  else writeState(s);
}
