// Library view: upload a flight log (+ optional anemometer log) and list the stored flights.
// Upload progress comes from XHR progress events; while the server parses, a spinner shows.
// A refused upload shows the server's message verbatim with its file / line / column.

import * as api from "../api.js";
import { navigate, readHash, writeParams } from "../state.js";
import { h, $, duration, errorBox, localWhen } from "../util.js";
import { fmtDistance, unitsText } from "../units.js";

// Column-mapping presets of the merged research logs (DESIGN §2.3); "" = detect the DJI dialect
// (every DJI CSV export, Litchi, djiparsetxt, raw DJI records up to format version 12);
// "custom" = a JSON column mapping typed in the box below (homewind.ingest.mapped's keys).
const MAPPINGS = [
  ["", "Detect from the header (any DJI export or raw flight record)"],
  ["nmt-m600p", "nmt-m600p — merged M600 Pro + TriSonica CSV"],
  ["cmu-m100", "cmu-m100 — CMU Matrice 100 package-delivery CSV"],
  ["custom", "Custom JSON mapping… (another merged research CSV)"],
];
const MAPPING_EXAMPLE = '{"time": "Seconds", "v_north": "Vx", "v_east": "Vy", "v_up": "Vz", "yaw": "Yaw", "lat": "Lat", "lon": "Lon"}';

/** The mapping field to send: "" (detect), a preset name, or the custom JSON text (checked to be an object). */
function mappingValue(select, text) {
  if (select.value !== "custom") return select.value;
  const raw = text.value.trim();
  let parsed;
  try {
    parsed = JSON.parse(raw);
  } catch (e) {
    throw new Error(`The custom column mapping is not valid JSON: ${e.message}`);
  }
  if (!parsed || typeof parsed !== "object" || Array.isArray(parsed)) throw new Error(`The custom column mapping must be a JSON object, e.g. ${MAPPING_EXAMPLE}`);
  return raw;
}

/** The mapping that re-reads a log the way the checks suggest: the one sent, plus the convention keys. */
function rereadMapping(sent, reread) {
  if (!sent) return JSON.stringify(reread);
  const base = sent.trim().startsWith("{") ? JSON.parse(sent) : { preset: sent };
  return JSON.stringify({ ...base, ...reread });
}

/** "x/y swapped, mph read as m/s" in a pilot's words. */
function conventionText(reread) {
  return [reread.convention, reread.height_convention].filter(Boolean).join("; ")
    .replaceAll("x/y swapped", "north/east swapped");
}
// the upload's airflow option (service.defaults.AIRFLOW_CHOICES)
const AIRFLOW = [
  ["auto", "Anemometer if one flew, else from attitude"],
  ["attitude", "Wind from attitude (set any anemometer aside)"],
  ["none", "None (no airflow)"],
];
const ORIENTUV = [
  ["std", "std (+U right, +V forward; default)"],
  ["ati", "ati"],
  ["otsm", "otsm"],
];

// the form's settings by the name a 422 gives (error.field), as their labels read
const FIELD_LABELS = {
  log: "Flight log", anemometer: "Anemometer log", mapping: "Column mapping", airflow: "Airflow",
  clock_offset_s: "Anemometer clock offset [s]", anemometer_rate_hz: "Anemometer output rate [Hz]",
  anemometer_order: "Field order of untagged lines", anemometer_start_utc: "Time of the first anemometer line (UTC)",
  orientuv: "Anemometer axes (orientuv)", utc_offset_h: "Flight log's clock zone [h from UTC]",
};

/** The refusal's title by what the server refused: a file (at a line, column or byte), or a setting of the form. */
export function uploadErrorTitle(err) {
  if (err.field) {
    const key = err.field.split(".")[0];
    return `This setting was refused: ${FIELD_LABELS[key] || err.field}`;
  }
  const offset = err.body?.error?.offset;
  if (err.file || err.line !== null || err.column !== null || (offset !== undefined && offset !== null)) return "This file could not be read";
  if (err.status === 401 || err.status === 403) return "This server needs a valid access token";
  if (err.status === 413) return "This upload is too large";
  if (err.status === 0) return "The server could not be reached";
  return "The server refused this upload";
}

function dropzone(id, title, hint, accept) {
  const input = h("input", { type: "file", id, name: id, accept, class: "visually-hidden-file" });
  const nameLine = h("div", { class: "file-name", "data-testid": `${id}-name` }, "No file chosen");
  // a chosen file can be taken back (e.g. the anemometer log of a refused upload)
  const clear = h("button", { type: "button", class: "small", id: `${id}-clear`, hidden: true, "aria-label": `Clear the ${title.toLowerCase()}` }, "Clear");
  clear.addEventListener("click", (ev) => {
    ev.stopPropagation();
    input.value = "";
    input.dispatchEvent(new Event("change"));
  });
  const zone = h("div", { class: "dropzone", tabindex: "0", role: "button",
    "aria-label": `${title}: drop a file or press Enter to choose one` },
    h("div", {}, h("strong", {}, title)),
    h("div", { class: "muted small" }, hint),
    h("div", { class: "toolbar", style: "justify-content:center" }, nameLine, clear),
    h("label", { for: id, class: "small", style: "font-weight:400" }, "or choose a file: "),
    input);
  const show = () => {
    nameLine.textContent = input.files[0] ? `${input.files[0].name} (${(input.files[0].size / 1024).toFixed(0)} KiB)` : "No file chosen";
    clear.hidden = !input.files[0];
  };
  input.addEventListener("change", show);
  zone.addEventListener("click", (ev) => { if (ev.target === zone) input.click(); });
  zone.addEventListener("keydown", (ev) => {
    if (ev.target === zone && (ev.key === "Enter" || ev.key === " ")) { ev.preventDefault(); input.click(); }
  });
  zone.addEventListener("dragover", (ev) => { ev.preventDefault(); zone.classList.add("over"); });
  zone.addEventListener("dragleave", () => zone.classList.remove("over"));
  zone.addEventListener("drop", (ev) => {
    ev.preventDefault();
    zone.classList.remove("over");
    if (ev.dataTransfer.files.length) {
      const dt = new DataTransfer();
      dt.items.add(ev.dataTransfer.files[0]);
      input.files = dt.files;
      input.dispatchEvent(new Event("change"));   // same as choosing it: name shown, old error cleared
    }
  });
  return { zone, input };
}

/** One setting of the upload form: its label, the control, and a help line (``${id}-help``, which the
 * control names in its aria-describedby) when there is one. */
function field(control, label, help) {
  return h("div", {}, h("label", { for: control.id }, label), control,
    help ? h("div", { class: "small muted", id: `${control.id}-help` }, help) : null);
}

function uploadPanel(signal) {
  const log = dropzone("log-file", "Flight log (required)", "DJI flight-log CSV or a merged research CSV", ".csv,.txt,text/csv");
  const anemo = dropzone("anemometer-file", "Anemometer log (optional)", "TriSonica Mini log: timestamped lines, or bare lines plus their rate (below)", ".txt,.log,.csv");
  const mapping = h("select", { id: "mapping", name: "mapping" }, MAPPINGS.map(([v, t]) => h("option", { value: v }, t)));
  const mappingJson = h("textarea", { id: "mapping-json", name: "mapping_json", rows: "3", spellcheck: "false",
    placeholder: MAPPING_EXAMPLE, "aria-describedby": "mapping-json-help", style: "width:100%; font-family:monospace; font-size:0.8rem" });
  const mappingJsonBox = h("div", { id: "mapping-json-box", hidden: true },
    h("label", { for: "mapping-json" }, "Column mapping (JSON)"), mappingJson,
    h("div", { class: "small muted", id: "mapping-json-help" },
      "Which column is time, v_north, v_east, v_up or v_down, height, yaw, lat, lon, airflow_right / airflow_forward, with units (time_unit, speed_unit, height_unit…). Example: ", h("code", {}, MAPPING_EXAMPLE)));
  mapping.addEventListener("change", () => { mappingJsonBox.hidden = mapping.value !== "custom"; });
  const offset = h("input", { type: "number", id: "clock-offset", name: "clock_offset_s", value: "0", step: "0.1", "aria-describedby": "clock-offset-help" });
  // a log whose wall clock is local time without a zone (FlightReader, TXTlogToCSV): its warning asks for this
  const utcOffset = h("input", { type: "number", id: "utc-offset", name: "utc_offset_h", min: "-14", max: "14", step: "0.25",
    placeholder: "the log's own", "aria-describedby": "utc-offset-help" });
  const orient = h("select", { id: "orientuv", name: "orientuv" }, ORIENTUV.map(([v, t]) => h("option", { value: v }, t)));
  const airflow = h("select", { id: "airflow", name: "airflow", "aria-describedby": "airflow-help" },
    AIRFLOW.map(([v, t]) => h("option", { value: v }, t)));
  // logs of bare sensor lines (no logger timestamp) need the output rate; untagged lines
  // (numbers only) need the field order. The server's message asks for them by these names.
  const rate = h("input", { type: "number", id: "anemometer-rate", name: "anemometer_rate_hz", min: "0.1", max: "100", step: "any",
    placeholder: "from the timestamps", "aria-describedby": "anemometer-rate-help" });
  const start = h("input", { type: "text", id: "anemometer-start", name: "anemometer_start_utc",
    placeholder: "2023-04-19T14:10:05Z", autocomplete: "off", spellcheck: "false", "aria-describedby": "anemometer-start-help" });
  const order = h("input", { type: "text", id: "anemometer-order", name: "anemometer_order", placeholder: "S,D,U,V,W,T",
    autocomplete: "off", spellcheck: "false", "aria-describedby": "anemometer-order-help" });
  const progress = h("progress", { id: "upload-progress", max: "1", value: "0", "aria-label": "Upload progress" });
  const status = h("div", { class: "status", id: "upload-status", "aria-live": "polite" });
  const errors = h("div", { id: "upload-error" });
  const button = h("button", { class: "primary", type: "submit", id: "upload-button" }, "Upload and analyse");
  const progressWrap = h("div", { hidden: true, id: "upload-progress-wrap" }, progress, status);

  const form = h("form", { class: "panel", id: "upload-form", novalidate: true },
    h("h2", {}, "Add a flight"),
    h("div", { class: "grid-2" }, log.zone, anemo.zone),
    h("div", { class: "row" },
      field(mapping, ["Column mapping ", h("span", { class: "hint" }, "(merged logs)")]),
      field(airflow, "Airflow",
        "The wind from the attitude estimates the wind from the drone's tilt: choose it to see what a drone without an anemometer knows.")),
    h("div", { class: "row" },
      field(utcOffset, "Flight log's clock zone [h from UTC]",
        "Only for a log whose clock is local time without a zone (FlightReader, TXTlogToCSV: its warning says so), e.g. −7 for UTC−7."),
      field(offset, "Anemometer clock offset [s]",
        "Seconds added to the anemometer timestamps to match the flight log's UTC clock (e.g. −25200 for a logger on UTC−7). Cross-correlation then refines it.")),
    h("div", { class: "row" },
      field(rate, "Anemometer output rate [Hz]",
        "Only for a log of bare sensor lines without timestamps (e.g. 5); it is then aligned to the flight by cross-correlation."),
      field(order, "Field order of untagged lines",
        "Only when the lines carry numbers without the S, D, U… tags: the order of the fields, comma-separated.")),
    h("div", { class: "row" },
      field(start, "Time of the first anemometer line (UTC)",
        "Only for bare lines with a rate: ISO-8601, e.g. 2023-04-19T14:10:05Z. Without it they are placed by cross-correlation alone."),
      field(orient, "Anemometer axes (orientuv)"),
      h("div", { style: "align-self:end; padding-top:10px" }, button)),
    mappingJsonBox,
    progressWrap,
    errors);

  // a new choice makes the previous refusal stale: take it off the page
  const clearError = () => {
    errors.replaceChildren();
    for (const el of [mapping, mappingJson, rate, start, airflow, utcOffset]) el.removeAttribute("aria-invalid");
  };
  log.input.addEventListener("change", clearError);
  anemo.input.addEventListener("change", clearError);
  mapping.addEventListener("change", clearError);
  airflow.addEventListener("change", clearError);
  utcOffset.addEventListener("input", clearError);
  mappingJson.addEventListener("input", clearError);
  rate.addEventListener("input", clearError);

  // the form's files and options, with the mapping field given (a re-read sends another one)
  const formData = (mappingText) => {
    const data = new FormData();
    data.append("log", log.input.files[0]);
    if (anemo.input.files[0]) {
      data.append("anemometer", anemo.input.files[0]);
      data.append("clock_offset_s", offset.value || "0");
      data.append("orientuv", orient.value);
      if (rate.value.trim()) data.append("anemometer_rate_hz", rate.value.trim());
      if (order.value.trim()) data.append("anemometer_order", order.value.trim());
      if (start.value.trim()) data.append("anemometer_start_utc", start.value.trim());
    }
    if (mappingText) data.append("mapping", mappingText);
    if (airflow.value !== "auto") data.append("airflow", airflow.value);
    if (utcOffset.value.trim()) data.append("utc_offset_h", utcOffset.value.trim());
    return data;
  };

  // the checks prefer another axis / unit convention: offer the re-read as one click before opening
  const offerReread = (row, summary, sent) => {
    const reread = summary.checks.reread;
    const why = (summary.checks.reasons || []).filter((r) => r.startsWith("axis check") || r.startsWith("height check"));
    const again = h("button", { type: "button", class: "primary", id: "reread-button" }, `Re-read with ${conventionText(reread)}`);
    const asLogged = h("button", { type: "button", id: "open-as-logged" }, "Open as logged");
    const offer = h("div", { class: "note warn", id: "reread-offer", role: "alert" },
      h("strong", {}, `“${row.name}” fits GNSS much better read another way`),
      h("ul", { style: "margin:4px 0 8px; padding-left:20px" }, why.map((w) => h("li", {}, unitsText(w)))),
      h("div", { class: "toolbar" }, again, asLogged));
    asLogged.addEventListener("click", () => navigate("flight", row.id));
    again.addEventListener("click", async () => {
      again.disabled = true;
      asLogged.disabled = true;
      status.className = "status busy";
      status.replaceChildren(h("span", { class: "spinner", "aria-hidden": "true" }), `Re-reading with ${conventionText(reread)}…`);
      progressWrap.hidden = false;
      try {
        const resp = await api.uploadFlight(formData(rereadMapping(sent, reread)), {});
        if (signal.aborted) return;
        await api.deleteFlight(row.id);   // the as-logged copy would only be a wrong twin in the library
        navigate("flight", (resp.flight || resp).id);
      } catch (err) {
        if (signal.aborted) return;
        progressWrap.hidden = true;
        offer.replaceWith(errorBox(err, "The re-read was refused"));
      }
    });
    progressWrap.hidden = true;
    errors.replaceChildren(offer);
  };

  form.addEventListener("submit", async (ev) => {
    ev.preventDefault();
    clearError();
    if (!log.input.files[0]) {
      errors.append(h("div", { class: "note warn", role: "alert" }, "Choose a flight log first."));
      return;
    }
    let sent;
    try {
      sent = mappingValue(mapping, mappingJson);
    } catch (err) {
      mappingJson.setAttribute("aria-invalid", "true");
      errors.append(h("div", { class: "note error", role: "alert", id: "mapping-json-error" }, err.message));
      return;
    }
    const data = formData(sent);
    button.disabled = true;
    progressWrap.hidden = false;
    progress.value = 0;
    status.className = "status busy";
    status.replaceChildren("Uploading… 0 %");
    try {
      const resp = await api.uploadFlight(data, {
        onProgress: (f) => { progress.value = f; status.replaceChildren(`Uploading… ${(f * 100).toFixed(0)} %`); },
        onUploaded: () => {
          progress.value = 1;
          status.replaceChildren(h("span", { class: "spinner", "aria-hidden": "true" }), "Parsing and checking the log on the server…");
        },
      });
      if (signal.aborted) return;
      const row = resp.flight || resp;   // 201 {"flight": row, "summary": ...}
      status.className = "status";
      if (resp.duplicate) {
        // 200: the library already holds these files read this way; nothing was added
        progressWrap.hidden = true;
        errors.replaceChildren(h("div", { class: "note", id: "duplicate-note", role: "status" },
          h("strong", {}, "Already in the library. "),
          `These files were uploaded before as “${row.name}”${row.local_start ? ` (${localWhen(row.local_start, row.timezone)})` : ""}; no copy was added. `,
          h("a", { href: `#/flight/${encodeURIComponent(row.id)}`, id: "duplicate-link" }, `Open “${row.name}”`)));
        return;
      }
      if (resp.summary?.checks?.reread) {
        status.replaceChildren(`Stored “${row.name}”.`);
        offerReread(row, resp.summary, sent);
        return;
      }
      status.replaceChildren(`Stored “${row.name}”. Opening…`);
      navigate("flight", row.id);
    } catch (err) {
      if (signal.aborted) return;
      progressWrap.hidden = true;
      const box = errorBox(err, uploadErrorTitle(err));
      // a binary file has no lines: a raw flight record's refusal names the byte offset instead
      const offsetAt = err.body?.error?.offset;
      if (offsetAt !== undefined && offsetAt !== null) box.append(h("p", { class: "small", "data-testid": "error-offset" }, `byte offset ${offsetAt}`));
      if (err.field && err.field.startsWith("mapping") && mapping.value === "custom") mappingJson.setAttribute("aria-invalid", "true");
      // a merged research CSV refused for want of a mapping: point at the mapping menu
      if (/column mapping/i.test(err.message || "") && !mapping.value) {
        mapping.setAttribute("aria-invalid", "true");
        box.append(h("p", { class: "small", id: "mapping-hint" }, "Choose a preset (or “Custom JSON mapping…”) under “Column mapping” below the drop zones, then upload again."));
      }
      // an anemometer log without timestamps: the rate field is what the message asks for
      if (err.column === "timestamp" && anemo.input.files[0] && err.file === anemo.input.files[0].name && !rate.value.trim()) {
        rate.setAttribute("aria-invalid", "true");
        box.append(h("p", { class: "small", id: "rate-hint" }, "Enter the sensor's rate under “Anemometer output rate [Hz]”, then upload again."));
      }
      if (err.field === "anemometer_start_utc") start.setAttribute("aria-invalid", "true");
      if (err.field === "airflow") airflow.setAttribute("aria-invalid", "true");
      if (err.field === "utc_offset_h") utcOffset.setAttribute("aria-invalid", "true");
      errors.replaceChildren(box);
    } finally {
      button.disabled = false;
    }
  });
  return form;
}

// the columns a pilot sorts by; value(row) is the sort key (null sorts last)
const COLUMNS = [
  { key: "name", label: "Name", text: true, value: (r) => r.name.toLowerCase() },
  { key: "when", label: "Date, local time", text: true, value: (r) => r.start_utc || null },
  { key: "aircraft", label: "Aircraft", text: true, value: (r) => (r.aircraft || "").toLowerCase() || null },
  { key: "duration", label: "Duration", value: (r) => r.duration_s },
  { key: "distance", label: "Max distance", value: (r) => r.max_distance_m },
  { key: "anemometer", label: "Anemometer", text: true, value: (r) => (r.airflow_source === "anemometer" ? 0 : 1) },
  { key: "airflow", label: "Airflow from", text: true, value: (r) => r.airflow_source || null },
  { key: "dialect", label: "Log", text: true, value: (r) => r.dialect || null },
];
const DEFAULT_VIEW = { sort: "when", dir: -1 };   // newest first
const view = { ...DEFAULT_VIEW, filter: "" };   // kept while the page lives, and in the URL

/** The table's sort and filter from the URL (``#/library?sort=distance&dir=asc&q=mini``), where it says. */
function readView() {
  const { params } = readHash();
  if (COLUMNS.some((c) => c.key === params.get("sort"))) view.sort = params.get("sort");
  if (["asc", "desc"].includes(params.get("dir"))) view.dir = params.get("dir") === "asc" ? 1 : -1;
  if (params.has("q")) view.filter = params.get("q");
}

/** The table's sort and filter into the URL, so a link or Back restores them (defaults left out). */
function writeView() {
  const p = {};
  if (view.sort !== DEFAULT_VIEW.sort || view.dir !== DEFAULT_VIEW.dir) {
    p.sort = view.sort;
    p.dir = view.dir > 0 ? "asc" : "desc";
  }
  if (view.filter.trim()) p.q = view.filter;
  writeParams(p);
}

const whenText = (r) => (r.local_start ? localWhen(r.local_start, r.timezone) : "time unknown");
/** Everything a filter word may match in a row (what the row shows, plus the zone). */
const haystack = (r) => [r.name, whenText(r), r.aircraft, r.dialect, r.airflow_source || "no airflow",
  r.airflow_source === "anemometer" ? "anemometer" : "", r.timezone].filter(Boolean).join(" ").toLowerCase();

function sortRows(rows) {
  const col = COLUMNS.find((c) => c.key === view.sort) || COLUMNS[0];
  return rows.slice().sort((a, b) => {
    const va = col.value(a);
    const vb = col.value(b);
    if (va === null || va === undefined) return vb === null || vb === undefined ? 0 : 1;
    if (vb === null || vb === undefined) return -1;
    return (va < vb ? -1 : va > vb ? 1 : 0) * view.dir;
  });
}

function flightTable(rows, refresh) {
  if (!rows.length) return h("p", { class: "muted" }, "No flights yet.");
  const words = view.filter.toLowerCase().split(/\s+/).filter(Boolean);
  const shown = sortRows(rows.filter((r) => words.every((w) => haystack(r).includes(w))));
  const body = shown.map((row) => {
    const del = h("button", { class: "small danger", type: "button", "aria-label": `Delete ${row.name}` }, "Delete");
    del.addEventListener("click", async () => {
      if (del.dataset.armed !== "1") {   // two-step delete instead of a blocking confirm()
        del.dataset.armed = "1";
        del.textContent = "Really delete?";
        return;
      }
      del.disabled = true;
      try {
        await api.deleteFlight(row.id);
        refresh();
      } catch (err) {
        del.replaceWith(errorBox(err, "Delete failed"));
      }
    });
    return h("tr", { "data-flight-id": row.id },
      h("td", { class: "text", "data-col": "name" }, h("a", { href: `#/flight/${encodeURIComponent(row.id)}` }, row.name)),
      h("td", { class: "text", "data-col": "when", title: row.start_utc ? `UTC ${row.start_utc}` : "the log has no absolute time, or its position is unknown" }, whenText(row)),
      h("td", { class: "text", "data-col": "aircraft" }, row.aircraft || "—"),
      h("td", { "data-col": "duration" }, duration(row.duration_s)),
      h("td", { "data-col": "distance", "data-value": row.max_distance_m ?? "" }, fmtDistance(row.max_distance_m, 0)),
      h("td", { class: "text", "data-col": "anemometer" }, row.airflow_source === "anemometer" ? "yes" : "no"),
      h("td", { class: "text", "data-col": "airflow" }, row.airflow_source || "none"),
      h("td", { class: "text", "data-col": "dialect" }, `${row.dialect || "—"}${row.has_gnss ? "" : " · no GNSS"}`),
      h("td", { class: "text" }, row.sample ? h("span", { class: "muted" }, "bundled sample") : del));
  });
  const head = COLUMNS.map((c) => {
    const sorted = view.sort === c.key;
    const btn = h("button", { type: "button", class: "sort", "data-sort": c.key }, c.label);
    btn.addEventListener("click", () => {
      view.dir = sorted ? -view.dir : (c.text && c.key !== "when" ? 1 : -1);
      view.sort = c.key;
      writeView();
      refresh(false);
    });
    return h("th", { class: c.text ? "text" : "", "aria-sort": sorted ? (view.dir > 0 ? "ascending" : "descending") : "none" }, btn);
  });
  return h("div", { class: "table-wrap" }, h("table", { id: "flights-table" },
    h("thead", {}, h("tr", {}, head, h("th", { class: "text" }, ""))),
    h("tbody", {}, body)),
  shown.length ? null : h("p", { class: "muted", id: "no-match" }, `No flight matches “${view.filter}”.`));
}

export async function render(root, { signal }) {
  const samplesBox = h("section", { class: "panel", id: "samples" }, h("h2", {}, "Bundled samples"), h("p", { class: "muted" }, "Loading…"));
  const listBox = h("section", { class: "panel", id: "flights" }, h("h2", {}, "Your flights"), h("p", { class: "muted" }, "Loading…"));
  root.append(
    h("div", { class: "page-head" },
      h("div", {}, h("h1", {}, "Flight library"),
        h("p", { class: "muted", style: "margin:0" },
          "Upload a DJI flight log to see how well each return-home method would have brought the drone back without GNSS."))),
    h("div", { class: "stack" }, uploadPanel(signal), samplesBox, listBox));

  let lastRows = null;
  readView();
  writeView();
  const filterBox = h("input", { type: "search", id: "flight-filter", placeholder: "name, date, aircraft, airflow…",
    value: view.filter, "aria-label": "Filter the flights" });
  const tools = h("div", { class: "library-tools" },
    h("div", {}, h("label", { for: "flight-filter", style: "margin-top:0" }, "Filter"), filterBox),
    h("p", { class: "small muted", style: "margin:0" }, "Click a column to sort. Dates are the log's start in the local time of its takeoff point."));
  const drawTable = (own) => listBox.replaceChildren(h("h2", {}, "Your flights"), own.length ? tools : null,
    flightTable(own, refresh), h("p", { class: "small muted", id: "flight-count" },
      `${own.length} flight${own.length === 1 ? "" : "s"}`));
  filterBox.addEventListener("input", () => {
    view.filter = filterBox.value;
    writeView();
    if (lastRows) refresh(false);
  });
  const refresh = async (fetchAgain = true) => {
    if (!fetchAgain && lastRows) {   // a sort or a filter: no request
      const typing = document.activeElement === filterBox;
      const sortKey = document.activeElement?.dataset?.sort;
      drawTable(lastRows);
      if (typing) filterBox.focus();
      else if (sortKey) listBox.querySelector(`button[data-sort="${sortKey}"]`)?.focus();
      return;
    }
    let rows;
    try {
      rows = await api.listFlights();
    } catch (err) {
      if (signal.aborted) return;
      listBox.replaceChildren(h("h2", {}, "Your flights"), errorBox(err, "Could not list the flights"));
      return;
    }
    if (signal.aborted) return;
    rows = Array.isArray(rows) ? rows : rows.flights || [];
    const samples = rows.filter((r) => r.sample);
    const own = rows.filter((r) => !r.sample);
    // titles and descriptions come from GET /api/samples; the rows alone are enough to open them
    let info = {};
    try {
      const data = await api.listSamples();
      info = Object.fromEntries((data.samples || []).filter((x) => x.flight_id).map((x) => [x.flight_id, x]));
    } catch {
      info = {};
    }
    if (signal.aborted) return;
    samplesBox.replaceChildren(h("h2", {}, "Bundled samples"),
      h("p", { class: "small muted" }, "Synthetic flights made by Homewind, with known wind and anemometer data. One click opens the analysis."),
      samples.length
        ? h("div", { class: "cards", id: "sample-buttons" }, samples.map((r) => {
          const x = info[r.id] || {};
          return h("a", { class: "card sample-card", href: `#/flight/${encodeURIComponent(r.id)}`, "data-sample": r.name,
            style: "text-decoration:none; color:inherit" },
            h("div", { class: "value", style: "font-size:1rem" }, x.title || r.name),
            h("div", { class: "sub" }, `${duration(r.duration_s)} · airflow ${r.has_airflow ? "yes" : "no"}`),
            x.description ? h("div", { class: "sub", style: "margin-top:4px" }, x.description) : null);
        }))
        : h("p", { class: "muted" }, "No bundled samples in this library."));
    lastRows = own;
    drawTable(own);
    root.dataset.ready = "true";
  };
  await refresh();

}
