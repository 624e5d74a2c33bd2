// Small shared helpers: DOM building, number formatting, method metadata, downloads.

/** h("div", {class: "x", onclick: fn}, child, "text") -> Element. */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === null || value === undefined || value === false) continue;
    if (key.startsWith("on") && typeof value === "function") el.addEventListener(key.slice(2), value);
    else if (key === "class") el.className = value;
    else if (key === "dataset") Object.assign(el.dataset, value);
    else if (key in el && typeof value !== "string") el[key] = value;
    else el.setAttribute(key, value === true ? "" : value);
  }
  for (const child of children.flat(Infinity)) {
    if (child === null || child === undefined || child === false) continue;
    el.append(child instanceof Node ? child : document.createTextNode(String(child)));
  }
  return el;
}

export const $ = (sel, root = document) => root.querySelector(sel);

/** Fixed-decimals number or an em dash for missing values. */
export function num(value, digits = 1) {
  if (value === null || value === undefined || Number.isNaN(value)) return "—";
  return Number(value).toFixed(digits);
}
export const pct = (fraction, digits = 0) =>
  fraction === null || fraction === undefined ? "—" : `${(fraction * 100).toFixed(digits)} %`;

/** Seconds -> "m:ss" (or "h:mm:ss"). */
export function duration(seconds) {
  if (seconds === null || seconds === undefined) return "—";
  const s = Math.round(seconds);
  const hh = Math.floor(s / 3600);
  const mm = Math.floor((s % 3600) / 60);
  const ss = String(s % 60).padStart(2, "0");
  return hh ? `${hh}:${String(mm).padStart(2, "0")}:${ss}` : `${mm}:${ss}`;
}

// Method ids, what they are (tooltips) and one colour each, the same in every plot and table.
export const METHODS = [
  { id: "replay", label: "replay", color: "#d62728",
    help: "Paper, β = 0: fly the forward velocities backwards (no airflow correction)." },
  { id: "wpm", label: "wpm", color: "#9467bd",
    help: "Paper's Weighted Proportion Method: reversed velocities scaled by α + β·(airflow now / airflow then)." },
  { id: "lasso", label: "lasso", color: "#8c564b",
    help: "Paper's ML method: LASSO maps airflow to speed, then flies straight at the believed home." },
  { id: "bearing", label: "bearing", color: "#7f7f7f",
    help: "ArduPilot-style dead-reckon home: last known bearing at cruise air speed, no wind correction." },
  { id: "triangle", label: "triangle", color: "#1f77b4",
    help: "Wind triangle, straight home: crab into the wind estimated at GNSS loss." },
  { id: "triangle_retrace", label: "triangle_retrace", color: "#2ca02c",
    help: "Wind-corrected retrace: the forward path flown backwards, corrected for the estimated wind." },
  // the caveat belongs in the tooltip itself: a pilot choosing flow from the checkbox list
  // must learn that it flies low before reading any result
  { id: "flow", label: "flow", color: "#ff7f0e",
    help: "Optical flow, flown low: descend low (20 m above takeoff unless set otherwise) and fly home on the downward vision sensor's ground velocity, so a wind change does not build up in the position estimate. "
      + "Only as safe as the terrain below that height (trees, masts, buildings and power lines are not modelled); needs light and ground texture." },
];
export const METHOD_IDS = METHODS.map((m) => m.id);
export const methodInfo = (id) => METHODS.find((m) => m.id === id) || { id, label: id, color: "#444", help: id };

/** A method name with its tooltip (title) and colour swatch. */
export function methodCell(id) {
  const info = methodInfo(id);
  return h("span", {},
    h("span", { class: "swatch", style: `background:${info.color}`, "aria-hidden": "true" }),
    h("abbr", { class: "method-name", title: info.help }, info.label));
}

/** Save text as a file in the browser (client-side export). */
export function download(filename, text, type = "text/plain") {
  const blob = new Blob([text], { type });
  const url = URL.createObjectURL(blob);
  const a = h("a", { href: url, download: filename, style: "display:none" });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

/** Rows (arrays) -> CSV text with RFC 4180 quoting. */
export function toCsv(rows) {
  const cell = (v) => {
    const s = v === null || v === undefined ? "" : String(v);
    return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
  };
  return rows.map((r) => r.map(cell).join(",")).join("\n") + "\n";
}

export function debounce(fn, ms) {
  let timer = null;
  const wrapped = (...args) => {
    clearTimeout(timer);
    timer = setTimeout(() => fn(...args), ms);
  };
  wrapped.flush = (...args) => {
    clearTimeout(timer);
    fn(...args);
  };
  return wrapped;
}

/** The server's error, message verbatim, plus file / line / column when it names them. */
export function errorBox(err, title = "The server refused this") {
  const where = [];
  if (err.file) where.push(`file ${err.file}`);
  if (err.line !== null && err.line !== undefined) where.push(`line ${err.line}`);
  if (err.column !== null && err.column !== undefined) where.push(`column ${err.column}`);
  return h("div", { class: "note error", role: "alert" },
    h("strong", { "data-testid": "error-title" }, title),
    h("p", { class: "error-message", "data-testid": "error-message" }, err.message || String(err)),
    where.length ? h("p", { class: "small", "data-testid": "error-where" }, where.join(" · ")) : null);
}

export const isAbort = (err) => err && (err.name === "AbortError");

/** "Sat 14 May 2026, 11:30 (Europe/Paris)": the log's start in the home point's zone, as the server gave it. */
export function localWhen(iso, zone) {
  // the ISO text carries the local wall clock and its offset: show that clock, not the browser's
  const m = /^(\d{4})-(\d{2})-(\d{2})T(\d{2}):(\d{2})/.exec(iso || "");
  if (!m) return "time unknown";
  const date = new Date(Date.UTC(+m[1], +m[2] - 1, +m[3]));
  const day = date.toLocaleDateString("en-GB", { weekday: "short", day: "numeric", month: "short", year: "numeric", timeZone: "UTC" });
  return `${day}, ${m[4]}:${m[5]}${zone ? ` (${zone})` : ""}`;
}

