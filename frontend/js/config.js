// Server settings the dashboard needs before drawing (GET /api/config): today only the opt-in
// base map. Without HOMEWIND_TILE_URL `map` is null and no plot asks anything of another host.

import { request } from "./api.js";

let configPromise = null;

/** {map: {tile_url, attribution, origin} | null}, fetched once per page; a failure means "no map". */
export function getConfig() {
  if (!configPromise) configPromise = request("GET", "/api/config").catch(() => ({ map: null }));
  return configPromise;
}
