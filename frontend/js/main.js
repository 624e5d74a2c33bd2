// Entry point: hash router. Each view module exports render(root, {id, params, signal});
// `signal` is aborted when the user leaves the view, which cancels the view's requests and
// tells it to stop touching the page.

import * as api from "./api.js";
import { hashFor, readHash } from "./state.js";
import { h } from "./util.js";
import { getSystem, setSystem } from "./units.js";
import * as library from "./views/library.js";
import * as flight from "./views/flight.js";
import * as evaluate from "./views/evaluate.js";

const VIEWS = { library, flight, evaluate };
let current = null;

function route() {
  performance.clearMarks();
  performance.mark("homewind:route");   // the benchmark times views from here
  if (current) current.abort();
  current = new AbortController();
  let state = readHash();
  // the unit system is kept across views: a link inside the app has no units=, so carry it over
  if (!state.params.has("units") && getSystem() !== "metric") {
    state.params.set("units", getSystem());
    history.replaceState(null, "", hashFor(state.view, state.id, state.params));
    state = readHash();
  }
  setSystem(state.params.get("units"));
  unitSwitch.value = getSystem();
  for (const a of document.querySelectorAll("[data-nav]")) {
    const active = a.dataset.nav === state.view || (state.view === "flight" && a.dataset.nav === "library");
    a.classList.toggle("active", active);
    if (active) a.setAttribute("aria-current", "page");
    else a.removeAttribute("aria-current");
  }
  const root = document.getElementById("app");
  if (window.Plotly) for (const el of root.querySelectorAll(".js-plotly-plot")) window.Plotly.purge(el);
  root.replaceChildren();
  root.dataset.view = state.view;
  root.dataset.ready = "false";
  root.dataset.interactive = "false";
  Promise.resolve(VIEWS[state.view].render(root, { ...state, signal: current.signal })).catch((err) => {
    if (err && err.name === "AbortError") return;
    console.error(err);
  });
}

/** A bar under the header asking for the API token when the server requires one. */
async function tokenBar() {
  let health;
  try {
    health = await api.getHealth();
  } catch {
    return;   // the views show their own errors
  }
  if (!health.token_required) return;
  const input = h("input", { type: "password", id: "api-token", autocomplete: "off", value: api.getToken(), style: "max-width:280px" });
  const state = h("span", { class: "small", id: "api-token-state" }, api.getToken() ? "token set for this tab" : "no token yet");
  const form = h("form", { class: "note warn token-bar", id: "token-bar" },
    h("label", { for: "api-token", style: "display:inline; margin-right:8px" }, "This server needs an access token for uploads and analyses:"),
    input, " ", h("button", { type: "submit", class: "small" }, "Use token"), " ", state);
  form.addEventListener("submit", (ev) => {
    ev.preventDefault();
    api.setToken(input.value.trim());
    state.textContent = api.getToken() ? "token set for this tab" : "no token yet";
    route();
  });
  document.querySelector(".topbar").after(form);
}

// metric / imperial for everything shown (the API stays SI); the choice is in the URL
const unitSwitch = h("select", { id: "units", "aria-label": "Units", title: "Units shown: metric (m, m/s) or imperial (ft, mph)" },
  h("option", { value: "metric" }, "m, m/s"), h("option", { value: "imperial" }, "ft, mph"));
unitSwitch.addEventListener("change", () => {
  const { view, id, params } = readHash();
  params.set("units", unitSwitch.value);
  setSystem(unitSwitch.value);
  location.hash = hashFor(view, id, params);   // the view redraws in the new units
});
document.querySelector(".topbar nav").append(h("label", { class: "units-switch" }, "Units ", unitSwitch));

window.addEventListener("hashchange", route);
if (!location.hash) history.replaceState(null, "", "#/library");
route();
tokenBar();
