// Units for people: metric (m, m/s) or imperial (ft, mph) for everything the dashboard shows.
// The API stays SI; only the display converts. The choice lives in the URL (`units=imperial`),
// set by the switch in the top bar (main.js), and is read once per route.

export const FT = 0.3048;     // m per ft (DESIGN §1)
export const MPH = 0.44704;   // m/s per mph

let system = "metric";

export const SYSTEMS = ["metric", "imperial"];
export const getSystem = () => system;
export function setSystem(name) {
  system = name === "imperial" ? "imperial" : "metric";
  return system;
}
export const imperial = () => system === "imperial";

/** Metres -> the display length unit. */
export const len = (m) => (m === null || m === undefined || Number.isNaN(m) ? m : imperial() ? m / FT : m);
/** m/s -> the display speed unit. */
export const speed = (v) => (v === null || v === undefined || Number.isNaN(v) ? v : imperial() ? v / MPH : v);
export const lenUnit = () => (imperial() ? "ft" : "m");
export const speedUnit = () => (imperial() ? "mph" : "m/s");
/** Arrays (nulls kept). */
export const lenArr = (a) => (Array.isArray(a) && imperial() ? a.map(len) : a);
export const speedArr = (a) => (Array.isArray(a) && imperial() ? a.map(speed) : a);

const fixed = (v, digits) => (v === null || v === undefined || Number.isNaN(v) ? "—" : Number(v).toFixed(digits));
/** "12.3 m" / "40.4 ft". */
export const fmtLen = (m, digits = 1) => (m === null || m === undefined || Number.isNaN(m) ? "—" : `${fixed(len(m), digits)} ${lenUnit()}`);
export const fmtSpeed = (v, digits = 1) => (v === null || v === undefined || Number.isNaN(v) ? "—" : `${fixed(speed(v), digits)} ${speedUnit()}`);
/** A long distance: m / km, or ft / mi past 1 000 ft. */
export function fmtDistance(m, digits = 0) {
  if (m === null || m === undefined || Number.isNaN(m)) return "—";
  if (imperial()) {
    const ft = m / FT;
    return ft >= 5280 ? `${(ft / 5280).toFixed(2)} mi` : `${ft.toFixed(digits)} ft`;
  }
  return m >= 10000 ? `${(m / 1000).toFixed(2)} km` : `${m.toFixed(digits)} m`;
}
/** A threshold given in metres (5, 10, 20 m) as a label in the display unit. */
export const thresholdLabel = (m) => (imperial() ? `${Math.round(m / FT)} ft` : `${m} m`);

// --- server-written sentences ("flies home at 20 m above takeoff (σ 0.05 m/s …)")
// A number (sign, decimals, exponent) or a parenthesised tuple of them ("(3, -2) m/s"), then
// m, m/s or km as a whole unit: not km/h, m/s², mm, min, ms, "m/sec".
const NUM = String.raw`[+\-\u2212±]?\d+(?:\.\d+)?(?:[eE][+\-]?\d+)?`;
const WITH_UNIT = new RegExp(
  String.raw`(?<![\p{L}\p{N}.])(\(${NUM}(?:,\s*${NUM})*\)|${NUM})(\s?)(m\/s|km|m)(?![\p{L}\p{N}²³\/_])`, "gu");
const NUM_ONE = new RegExp(NUM, "gu");
const TO_IMPERIAL = { "m/s": [1 / MPH, "mph"], km: [1000 / FT / 5280, "mi"], m: [1 / FT, "ft"] };

/** Significant digits a number was written with ("20" 2, "0.05" 1, "3.0" 2). */
function significant(body) {
  const mantissa = body.replace(/[eE].*$/, "");
  const digits = mantissa.replace(".", "").replace(/^0+/, "");
  return Math.max(1, digits.length);
}

/** One written number in another unit, with at least the precision it was written with. */
function convertWritten(raw, factor) {
  const sign = /^[+\-\u2212±]/.test(raw) ? raw[0] : "";
  const body = sign ? raw.slice(1) : raw;
  const value = Number(body) * factor;
  if (!Number.isFinite(value)) return raw;
  if (/[eE]/.test(body)) return sign + value.toPrecision(significant(body));
  const decimals = (body.split(".")[1] || "").length;
  const need = value === 0 ? decimals
    : Math.max(decimals, significant(body) - Math.floor(Math.log10(Math.abs(value))) - 1);
  return sign + value.toFixed(Math.min(need, 6));
}

/**
 * Text the server wrote (scenario notes, a method's note, warnings, check reasons) in the display
 * units: with imperial on, every number in m, m/s or km becomes ft, mph or mi ("20 m above takeoff"
 * -> "66 ft above takeoff", "σ 0.05 m/s" -> "σ 0.11 mph"), keeping at least the precision it was
 * written with. Only the number right before the unit is read: a list such as "5 / 10 / 20 m"
 * would convert its last number only (the server writes none; the page builds its own such
 * lists from thresholdLabel). Other units (s, °, %, km/h, m/s²) and plain numbers stay as they are; metric:
 * the text unchanged. Error messages are not passed through here: they are shown verbatim.
 */
export function unitsText(text) {
  if (!imperial() || typeof text !== "string") return text;
  return text.replace(WITH_UNIT, (match, amount, space, unit) => {
    const [factor, name] = TO_IMPERIAL[unit];
    const converted = amount.startsWith("(")
      ? amount.replace(NUM_ONE, (n) => convertWritten(n, factor))
      : convertWritten(amount, factor);
    return `${converted}${space}${name}`;
  });
}
