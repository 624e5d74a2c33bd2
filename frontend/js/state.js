// URL state helpers shared by the router and the views (no view imports here, so no cycles).
// The whole state lives in the hash, e.g.
//   #/flight/<id>?preset=physical&alpha=0.9&beta=0.1&methods=replay,wpm&o.gamma_lo=0.8
// so a copied link reproduces the same view and, draws being seeded, the same result.

export const VIEW_NAMES = ["library", "flight", "evaluate"];

/** Parse location.hash into {view, id, params}. */
export function readHash() {
  const raw = location.hash.replace(/^#\/?/, "");
  const cut = raw.indexOf("?");
  const path = cut < 0 ? raw : raw.slice(0, cut);
  const query = cut < 0 ? "" : raw.slice(cut + 1);
  const parts = path.split("/").filter(Boolean).map(decodeURIComponent);
  const view = VIEW_NAMES.includes(parts[0]) ? parts[0] : "library";
  return { view, id: parts[1] || null, params: new URLSearchParams(query) };
}

/** Build a hash for a view (params: object or URLSearchParams). */
export function hashFor(view, id = null, params = null) {
  const path = id ? `#/${view}/${encodeURIComponent(id)}` : `#/${view}`;
  const q = params ? new URLSearchParams(params).toString() : "";
  return q ? `${path}?${q}` : path;
}

// keys owned by the page, not by a view: a view rewriting its query keeps them
const PAGE_KEYS = ["units"];

/** Replace the query of the current view without re-rendering (controls call this). */
export function writeParams(params) {
  const { view, id, params: current } = readHash();
  params = new URLSearchParams(params);
  for (const key of PAGE_KEYS) if (current.has(key) && !params.has(key)) params.set(key, current.get(key));
  const hash = hashFor(view, id, params);
  if (hash !== location.hash) history.replaceState(null, "", hash);
}

export function navigate(view, id = null, params = null) {
  location.hash = hashFor(view, id, params);
}
