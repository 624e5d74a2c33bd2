// What the flight page says before the plots: summary cards (duration, path, drift, wind),
// the log's warnings and the one-sentence verdict of a rescue result.

import { h, num, pct, duration, methodInfo } from "./util.js";
import { fmtDistance, fmtLen, fmtSpeed, unitsText } from "./units.js";

function card(label, value, sub, testid) {
  return h("div", { class: "card", "data-testid": testid }, h("div", { class: "label" }, label),
    h("div", { class: "value" }, value), sub ? h("div", { class: "sub" }, sub) : null);
}

export function summaryCards(row, summary) {
  const f = summary?.forward || {};
  const a = summary?.airflow || null;
  const flightInfo = summary?.flight || {};
  return h("div", { class: "cards", id: "summary-cards" },
    card("Duration", duration(row.duration_s ?? flightInfo.duration_s), `${row.samples ?? flightInfo.samples ?? "—"} samples, ${num(flightInfo.rate_hz, 1)} Hz`, "card-duration"),
    card("Path length", fmtDistance(f.path_length_m, 0), "dead-reckoned", "card-path"),
    card("Max distance from home", fmtDistance(f.max_distance_m, 0), null, "card-distance"),
    card("Forward drift vs GNSS", row.has_gnss === false || f.drift_max_m === null || f.drift_max_m === undefined ? "no GNSS" : `${fmtLen(f.drift_max_m, 1)} max`,
      f.drift_max_m !== null && f.drift_max_m !== undefined ? `${num(f.drift_max_pct, 2)} % of path; final ${fmtLen(f.drift_final_m, 1)}` : null, "card-drift"),
    windCard(a, flightInfo));
}

/** The wind card: from the anemometer, from the attitude (with the tilt law's fit), or unknown and why. */
function windCard(a, flightInfo) {
  if (!a) {
    const why = (flightInfo.warnings || []).find((w) => w.startsWith("wind from attitude not used"));
    return card("Wind", "unknown", why ? unitsText(why.replace("wind from attitude not used: ", "not from the attitude: "))
      : "no anemometer and no usable attitude: the simulation assumes a constant wind", "card-airflow");
  }
  const value = windText(a.wind_mean_calibrated_north ?? a.wind_mean_north, a.wind_mean_calibrated_east ?? a.wind_mean_east);
  if (a.source === "attitude") {
    const fit = a.fit || {};
    return card("Wind (from the attitude)", value,
      `mean while moving; tilt law R² ${num(fit.r2, 2)}, residual ${fmtSpeed(fit.rms_m_s, 2)}, scale ${fit.scale || "—"} (no anemometer)`, "card-airflow");
  }
  const cmp = a.attitude_comparison;
  const beside = cmp && cmp.rms_diff_m_s !== undefined && cmp.rms_diff_m_s !== null
    ? `; the attitude gives a wind within ${fmtSpeed(cmp.rms_diff_m_s, 1)} (RMS of 30 s means)` : "";
  return card("Wind (from the anemometer)", value,
    `mean while moving; k = ${num(a.calibration_k, 2)}; lag ${num(a.lag_s, 1)} s; corr ${num(a.corr_north, 2)} / ${num(a.corr_east, 2)}${beside}`, "card-airflow");
}

/** Wind as pilots say it: speed and the direction it blows FROM (the API gives north/east "towards"). */
function windText(north, east) {
  if (north === null || north === undefined || east === null || east === undefined) return "—";
  const speed = Math.hypot(north, east);
  if (speed < 0.05) return "calm";
  const from = (Math.atan2(east, north) * 180 / Math.PI + 180 + 360) % 360;
  return `${fmtSpeed(speed, 1)} from ${num(from, 0)}°`;
}

export function warningsBox(summary) {
  const list = [...(summary?.flight?.warnings || [])];
  const axisWarning = summary?.checks?.axis?.warning;
  if (axisWarning) list.push(axisWarning);
  if (summary?.airflow?.samples_invalid && summary.airflow.source !== "attitude") list.push(`${summary.airflow.samples_invalid} anemometer samples were invalid and ignored.`);
  if (!list.length) return h("div", { id: "warnings" });
  return h("div", { class: "note warn", id: "warnings" }, h("strong", {}, "Warnings"), h("ul", { style: "margin:4px 0 0; padding-left:20px" }, list.map((w) => h("li", {}, unitsText(w)))));
}

// what each method does, in a pilot's words (the plain sentence under the verdict)
const PLAIN = {
  replay: "flying the outbound route backwards",
  wpm: "flying the outbound route backwards, corrected by the airflow (the paper's weighted method)",
  lasso: "flying straight home at a speed learnt from the airflow (the paper's LASSO method)",
  bearing: "flying the last known bearing home without correcting for the wind",
  triangle: "flying straight home and crabbing into the wind it measured before the loss",
  triangle_retrace: "retracing the outbound route, corrected for the wind it measured",
  flow: "flying home low on the downward camera (optical flow)",
};

/** One sentence a pilot can read first: where GNSS was cut, the best method, the paper's baseline. */
export function verdictLine(result) {
  const ok = result.results.filter((r) => r.feasible !== false && r.landing_error_m?.median !== undefined);
  const where = `If GNSS had been jammed at t0 = ${num(result.loss.time_s, 0)} s, ${fmtDistance(result.loss.distance_m, 0)} from home`;
  if (!ok.length) return [`${where}, no chosen method could fly home in these conditions.`];
  const best = ok.reduce((a, b) => (b.landing_error_m.median < a.landing_error_m.median ? b : a));
  const replay = ok.find((r) => r.method === "replay");
  const within20 = best.success_rate?.["20m"];
  const parts = [
    `${where}, the best method here, `, h("strong", {}, best.method), `, would land a median ${fmtLen(best.landing_error_m.median, 1)} from home`,
    ` (95 % of draws within ${fmtLen(best.landing_error_m.p95, 1)}${within20 === undefined || within20 === null ? "" : `; ${pct(within20)} within ${fmtLen(20, 0)}`})`,
  ];
  // flow wins by flying low: the answer must not read as safe without the terrain caveat
  if (best.method === "flow") parts.push(" — flying low on optical flow, so only as safe as the terrain below it");
  if (replay && replay !== best) parts.push(`; replaying the route backwards (the paper's baseline) lands ${fmtLen(replay.landing_error_m.median, 1)} away`);
  parts.push(".");
  return parts;
}

/**
 * The verdict for a pilot who has not read the README: how far from home the drone was, which way
 * home works best in plain words, and whether that is close enough to land by eye (20 m).
 */
export function plainVerdict(result) {
  const ok = result.results.filter((r) => r.feasible !== false && r.landing_error_m?.median !== undefined);
  const far = fmtDistance(result.loss.distance_m, 0);
  if (!ok.length) return `Losing GNSS ${far} from home here, none of the chosen ways home would have worked.`;
  const best = ok.reduce((a, b) => (b.landing_error_m.median < a.landing_error_m.median ? b : a));
  const med = best.landing_error_m.median;
  const how = PLAIN[best.method] || methodInfo(best.method).label;
  const close = med <= 20 ? "close enough to land it by eye" : med <= 100 ? "near enough to see it, not to land blind"
    : "too far to find it without GNSS";
  return `Losing GNSS ${far} from home, the drone would most likely come back to within about ${fmtLen(med, 0)} of its takeoff point by ${how}: ${close}.`;
}
