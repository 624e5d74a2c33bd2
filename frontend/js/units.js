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
