// The researcher console: sign in with a token, then the studies, a study's links, monitor and data,
// a participant, and a live session watched or replayed. One page; the address's hash says which view
// (#studies, #s/SLUG/links | monitor | data, #s/SLUG/p/PARTICIPANT, #s/SLUG/watch/SESSION,
// #s/SLUG/replay/SESSION), so every view has a link of its own and Back works. docs/console.md.

import { ApiError, call, token, whenRefused } from "./api.js";
import { $, el } from "./dom.js";
import * as data from "./data.js";
import * as links from "./links.js";
import * as monitor from "./monitor.js";
import * as participant from "./participant.js";
import * as replay from "./replay.js";
import * as studies from "./studies.js";
import * as watch from "./watch.js";

const VIEWS = { studies, links, monitor, data, participant, watch, replay };
const TAB = { l: "links", links: "links", monitor: "monitor", data: "data", p: "participant", watch: "watch", replay: "replay" };
let current = null; // the view module showing
let me = null;      // whoami's answer

export function banner(words) {
  $("#banner").hidden = !words;
  $("#banner").textContent = words || "";
}

/** The view an address names: {view, slug, id}. */
function parse(hash) {
  const parts = hash.replace(/^#\/?/, "").split("/").map(decodeURIComponent);
  if (parts[0] === "s" && parts[1]) return { view: TAB[parts[2] ?? "links"] ?? "links", slug: parts[1], id: parts[3] ?? null };
  return { view: "studies" };
}

function crumbs({ view, slug, id }) {
  const items = [el("a", { href: "#studies" }, "Studies")];
  if (slug) items.push(el("a", { href: `#s/${slug}/links`, data: { slug } }, slug));
  if (view === "participant") items.push(el("span", {}, `participant ${id.slice(0, 8)}`));
  if (view === "watch") items.push(el("span", {}, `watching ${id.slice(0, 8)}`));
  if (view === "replay") items.push(el("span", {}, `replay of ${id.slice(0, 8)}`));
  $("#crumbs").replaceChildren(...items.flatMap((n, i) => (i ? [el("span", { className: "sep", attrs: { "aria-hidden": "true" } }, "›"), n] : [n])));
  $("#tabs").hidden = !slug;
  for (const a of document.querySelectorAll("#tabs a")) {
    a.href = `#s/${slug}/${a.dataset.tab}`;
    a.setAttribute("aria-current", a.dataset.tab === view ? "page" : "false");
  }
}

async function route() {
  if (!me) return;
  const where = parse(location.hash);
  current?.hide?.();
  banner(null);
  crumbs(where);
  for (const section of document.querySelectorAll(".view")) section.hidden = section.id !== `view-${where.view}`;
  document.body.dataset.view = where.view;
  current = VIEWS[where.view];
  try {
    await current.show(where, { me, banner });
    document.body.dataset.ready = where.view;
  } catch (err) {
    banner(err instanceof ApiError ? `${err.message} (HTTP ${err.status})` : String(err.message ?? err));
    document.body.dataset.ready = `${where.view}:error`;
  }
}

function signedOut(words) {
  current?.hide?.();
  current = null;
  me = null;
  token.clear();
  for (const section of document.querySelectorAll(".view")) section.hidden = section.id !== "view-signin";
  document.body.dataset.view = "signin";
  $("#tabs").hidden = true;
  $("#crumbs").replaceChildren();
  $("#who").textContent = "";
  $("#sign-out").hidden = true;
  $("#signin-error").textContent = words || "";
  $("#token").focus();
}

async function signIn() {
  try {
    me = await call("GET", "/api/admin/whoami");
  } catch (err) {
    signedOut(err instanceof ApiError ? `Refused: ${err.message}` : `The server did not answer: ${err.message}`);
    return;
  }
  $("#who").textContent = me.role === "admin" ? "admin" : `collaborator · ${me.studies.join(", ")}`;
  $("#sign-out").hidden = false;
  document.body.dataset.role = me.role;
  await route();
}

/** A token handed over in the address (`make run` prints /console/#token=...): kept in this tab, then
 *  taken out of the address bar and the history, so it is not left on screen or in a bookmark. */
function tokenFromAddress() {
  const m = /^#token=([^&]+)/.exec(location.hash);
  if (!m) return;
  token.set(decodeURIComponent(m[1]));
  history.replaceState(null, "", `${location.pathname}${location.search}#studies`);
}

function main() {
  tokenFromAddress();
  whenRefused((err) => signedOut(`Signed out: ${err.message}`));
  $("#signin-form").addEventListener("submit", (e) => {
    e.preventDefault();
    token.set($("#token").value.trim());
    $("#token").value = "";
    signIn();
  });
  $("#sign-out").addEventListener("click", () => signedOut("Signed out."));
  window.addEventListener("hashchange", route);
  if (token.get()) signIn();
  else signedOut();
}

main();
