// Results tables: one row per method (rescue result), the loss-sweep summary (one row per
// method over every moment of GNSS loss) and the pooled leaderboard (evaluate).

import { h, num, pct, methodCell } from "./util.js";
import { len, lenUnit, thresholdLabel, unitsText } from "./units.js";

// "Finished" is not "arrived": a retrace method always completes its plan wherever it really
// is, so the within-5/10/20 m columns are the measure of getting home (the tooltip says so)
export const FINISHED_HELP = "Share of draws where the method ended on its own criterion before its time limit "
  + "(a straight-line method: it believed it was home; a retrace method: it flew its whole plan, which it always does). "
  + "It says nothing about where the drone really was: the ≤ 5 / 10 / 20 m columns measure arriving.";
const RECORDED_HELP = "Share of the return flown in the wind this log recorded after the loss; past the end of the log "
  + "the mean of its last 30 s is held (a longer return flies more of it in that held wind).";

// built per draw: the headers and the figures follow the unit switch (the API's figures are metres)
const columns = () => [
  // short headers: with the recorded-wind column the table must still fit a 900 px panel
  [`Median [${lenUnit()}]`, (r) => num(len(r.landing_error_m?.median), 1), "Median landing error over the draws (CEP50)"],
  [`p95 [${lenUnit()}]`, (r) => num(len(r.landing_error_m?.p95), 1), "95th percentile of the landing error (R95)"],
  ["e/D", (r) => num(r.e_over_d_median, 3), "Median landing error divided by the distance from home at GNSS loss"],
  [`≤ ${thresholdLabel(5)}`, (r) => pct(r.success_rate?.["5m"]), "Share of draws landing within 5 m (16 ft) of home"],
  [`≤ ${thresholdLabel(10)}`, (r) => pct(r.success_rate?.["10m"]), "Share of draws landing within 10 m (33 ft) of home"],
  [`≤ ${thresholdLabel(20)}`, (r) => pct(r.success_rate?.["20m"]), "Share of draws landing within 20 m (66 ft) of home"],
  ["Finished", (r) => pct(r.finished_rate), FINISHED_HELP],
  ["Return [s]", (r) => num(r.return_time_s_median, 0), "Median duration of the return flight"],
];
// shown only when the return wind is the recorded one (null otherwise: no column of dashes)
const RECORDED_COLUMN = ["Recorded wind", (r) => pct(r.recorded_fraction), RECORDED_HELP];

function paramText(r) {
  const p = r.params || {};
  const parts = Object.entries(p).filter(([, v]) => v !== null && v !== undefined && typeof v !== "object")
    .map(([k, v]) => `${k} ${typeof v === "number" ? +v.toFixed(3) : v}`);
  return parts.join(", ");
}

function sortedBy(rows, value) {
  const key = (r) => (r.feasible === false ? Infinity : value(r) ?? Infinity);
  return rows.slice().sort((a, b) => key(a) - key(b));
}
const sortedByMedian = (rows) => sortedBy(rows, (r) => r.landing_error_m?.median);

/** Table of a rescue result's per-method rows, best median first; notes go in a row below. */
export function resultsTable(results, { id = "results-table", ranked = true } = {}) {
  const rows = ranked ? sortedByMedian(results) : results;
  const best = rows.find((r) => r.feasible !== false);
  const base = columns();
  const cols = rows.some((r) => r.recorded_fraction !== null && r.recorded_fraction !== undefined)
    ? [...base, RECORDED_COLUMN] : base;
  const width = cols.length + 1;
  const body = [];
  for (const r of rows) {
    body.push(h("tr", { class: r === best ? "best" : "", "data-method": r.method },
      h("td", {}, methodCell(r.method)),
      r.feasible === false
        ? h("td", { colspan: cols.length, class: "text muted" }, "infeasible")
        : cols.map(([, f]) => h("td", {}, f(r)))));
    const note = [paramText(r), unitsText(r.note)].filter(Boolean).join(" — ");
    if (note) body.push(h("tr", { class: "note-row", "data-note-for": r.method }, h("td", { colspan: width, class: "text notes" }, note)));
  }
  return h("div", { class: "table-wrap" }, h("table", { id },
    h("thead", {}, h("tr", {}, h("th", { class: "text" }, "Method"), cols.map(([t, , tip]) => h("th", { title: tip }, t)))),
    h("tbody", {}, body)));
}

const sweepColumns = () => [
  ["e/D median", (r) => num(r.e_over_d_median, 3), "Median over the moments of the landing error ÷ the distance from home at that moment"],
  ["e/D p90", (r) => num(r.e_over_d_p90, 3), "90th percentile over the moments of e/D: the bad moments"],
  [`Median error [${lenUnit()}]`, (r) => num(len(r.median_error_m), 1), "Median over the moments of the median landing error"],
  [`Moments ≤ ${thresholdLabel(20)}`, (r) => pct(r.share_within_20m), "Share of the moments of GNSS loss after which the median landing was within 20 m (66 ft) of home"],
  ["Moments", (r) => r.instants ?? "—", "Moments of GNSS loss this method was flown from"],
];

/** Loss-sweep summary rows (one per method, over every moment of loss), best e/D median first. */
export function sweepSummaryTable(summary, { id = "loss-sweep-table" } = {}) {
  const rows = sortedBy(summary, (r) => r.e_over_d_median);
  const best = rows.find((r) => r.feasible !== false && r.e_over_d_median !== null && r.e_over_d_median !== undefined);
  const SWEEP_COLUMNS = sweepColumns();
  return h("div", { class: "table-wrap" }, h("table", { id },
    h("thead", {}, h("tr", {}, h("th", { class: "text" }, "Method"), SWEEP_COLUMNS.map(([t, , tip]) => h("th", { title: tip }, t)))),
    h("tbody", {}, rows.map((r) => h("tr", { class: r === best ? "best" : "", "data-method": r.method },
      h("td", {}, methodCell(r.method)), SWEEP_COLUMNS.map(([, f]) => h("td", {}, f(r))))))));
}

/** Pooled leaderboard of an evaluate result (with a loss sweep: e/D over every moment too). */
export function pooledTable(pooled, { lossSweep = false } = {}) {
  const rows = sortedByMedian(pooled);
  const cols = [
    [`Median error [${lenUnit()}]`, (r) => num(len(r.landing_error_m?.median), 1), "Median landing error over every draw of every flight"],
    [`Mean error [${lenUnit()}]`, (r) => num(len(r.landing_error_m?.mean), 1), null],
    [`p95 error [${lenUnit()}]`, (r) => num(len(r.landing_error_m?.p95), 1), null],
    ["e/D median", (r) => num(r.e_over_d_median, 3), "Median of landing error ÷ distance from home at the loss: comparable across flights of different size"],
    ["e/D p90", (r) => num(r.e_over_d_p90, 3), "90th percentile of e/D: how bad the bad cases are"],
    [`≤ ${thresholdLabel(5)}`, (r) => pct(r.success_rate?.["5m"]), null],
    [`≤ ${thresholdLabel(10)}`, (r) => pct(r.success_rate?.["10m"]), null],
    [`≤ ${thresholdLabel(20)}`, (r) => pct(r.success_rate?.["20m"]), "Share of draws landing within 20 m (66 ft) of home"],
    ...(lossSweep ? [[`Moments ≤ ${thresholdLabel(20)}`, (r) => pct(r.share_within_20m), "Share of the moments of GNSS loss (all flights) after which the median landing was within 20 m"],
      ["Moments", (r) => r.instants ?? "—", "Moments of GNSS loss flown, over all flights"]] : []),
    ["Finished", (r) => pct(r.finished_rate), FINISHED_HELP],
    ["Flights", (r) => (Array.isArray(r.flights) ? r.flights.length : r.flights ?? "—"), null],
  ];
  return h("div", { class: "table-wrap" }, h("table", { id: "pooled-table" },
    h("thead", {}, h("tr", {}, h("th", { class: "text" }, "Rank"), h("th", { class: "text" }, "Method"),
      cols.map(([t, , tip]) => h("th", { title: tip }, t)))),
    h("tbody", {}, rows.map((r, i) => h("tr", { class: i === 0 ? "best" : "", "data-method": r.method },
      h("td", { class: "text" }, String(i + 1)),
      h("td", { class: "text" }, methodCell(r.method),
        r.leave_one_flight_out ? h("span", { class: "small muted", title: "trained on the other flights only, never on the one it is scored on" }, " (leave-one-flight-out)") : null),
      cols.map(([, f]) => h("td", {}, f(r))))))));
}
