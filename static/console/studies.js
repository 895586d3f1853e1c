// 1. Studies: every study the token may see, its kind, status, participants per cohort and condition and
// median time to complete; a new study from a pasted or uploaded protocol (the server's refusal shown at its
// JSON path, nothing stored); open, pause, close and copy.

import { ApiError, call } from "./api.js";
import { $, el, seconds } from "./dom.js";

const NEXT = { draft: ["open", "closed"], open: ["paused", "closed"], paused: ["open", "closed"], closed: [] };
const VERB = { open: "Open", paused: "Pause", closed: "Close" };
let wired = false;

/** Median seconds from start to completion of the study's completed participants (the monitor's figure). */
async function medianToComplete(study) {
  const m = await call("GET", `/api/admin/studies/${study.slug}/monitor`);
  return m.median_seconds;
}

function countsCell(counts) {
  const cohorts = Object.entries(counts);
  if (!cohorts.length) return el("span", { className: "muted" }, "none yet");
  return el("table", { className: "counts" },
    el("thead", {}, el("tr", {}, ["cohort", "condition", "started", "completed", "active", "abandoned"].map((h) => el("th", {}, h)))),
    el("tbody", {}, cohorts.flatMap(([cohort, byCondition]) => Object.entries(byCondition).map(([condition, n]) =>
      el("tr", { data: { cohort, condition } }, el("td", {}, cohort), el("td", {}, condition),
        ...["started", "completed", "active", "abandoned"].map((k) => el("td", { className: "n", data: { count: k } }, n[k])))))));
}

function actionsCell(study, refresh, say, admin) {
  const cell = el("div", { className: "actions" });
  for (const status of NEXT[study.status]) {
    const button = el("button", { type: "button", className: `small ${status === "closed" ? "danger" : ""}`, data: { action: status } }, VERB[status]);
    button.addEventListener("click", async () => {
      if (status === "closed" && button.dataset.armed !== "yes") { // closing cannot be undone: a second click
        button.dataset.armed = "yes";
        button.textContent = "Close for good?";
        setTimeout(() => { button.dataset.armed = ""; button.textContent = VERB.closed; }, 5000);
        return;
      }
      button.disabled = true;
      try {
        await call("PATCH", `/api/admin/studies/${study.slug}`, { status });
        await refresh();
      } catch (err) {
        button.disabled = false;
        say(err.message);
      }
    });
    cell.append(button);
  }
  if (!admin) return cell; // copying makes a study: the admin's alone, as creating one is
  const copy = el("button", { type: "button", className: "small secondary", data: { action: "copy" } }, "Copy");
  copy.addEventListener("click", () => {
    const input = el("input", { name: "copy-slug", placeholder: "new slug", spellcheck: false, attrs: { "aria-label": `Slug of the copy of ${study.slug}` } });
    const go = el("button", { type: "submit", className: "small" }, "Make the copy");
    const form = el("form", { className: "copy" }, input, go);
    form.addEventListener("submit", async (e) => {
      e.preventDefault();
      try {
        await copyStudy(study.slug, input.value.trim());
        await refresh();
      } catch (err) {
        say(err instanceof ApiError ? problemText(err) : err.message);
      }
    });
    copy.replaceWith(form);
    input.focus();
  });
  cell.append(copy);
  return cell;
}

/** A new draft with the study's kind, protocol and exclusions (POST .../copy, written to the audit log). */
const copyStudy = (slug, newSlug) => call("POST", `/api/admin/studies/${slug}/copy`, { slug: newSlug });

/** A refusal as lines: FastAPI's 422 list (loc, msg) or the one sentence. */
function problems(err) {
  if (Array.isArray(err.detail)) return err.detail.map((d) => ({ path: d.loc.filter((p) => p !== "body").join("."), message: d.msg }));
  const m = /^([A-Za-z_][\w.]*(?:\.\d+)*): (.*)$/s.exec(err.detail);
  return [m ? { path: m[1], message: m[2] } : { path: null, message: String(err.detail) }];
}

const problemText = (err) => problems(err).map((p) => (p.path ? `${p.path}: ${p.message}` : p.message)).join("; ");

/** Where in the JSON text the path's last key is (to select it), or null. */
function locate(source, path) {
  const keys = path.split(".").slice(1); // "protocol.layout.start" -> layout, start
  let from = 0;
  for (const key of keys) {
    if (/^\d+$/.test(key)) continue;
    const at = source.indexOf(`"${key}"`, from);
    if (at < 0) return null;
    from = at;
  }
  const key = keys.filter((k) => !/^\d+$/.test(k)).pop();
  return key ? [from, from + key.length + 2] : null;
}

function showErrors(list) {
  $("#create-errors").replaceChildren(...list.map(({ path, message }) =>
    el("p", { className: "error", data: { path: path ?? "" } }, path ? el("code", {}, path) : null, path ? ": " : null, message)));
}

function wire(refresh) {
  const form = $("#create");
  $("#new-study").addEventListener("click", () => {
    form.hidden = false;
    form.slug.focus();
  });
  $("#create-cancel").addEventListener("click", () => { form.hidden = true; showErrors([]); });
  $("#protocol-file").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (file) $("#protocol").value = await file.text();
  });
  form.addEventListener("submit", async (e) => {
    e.preventDefault();
    const source = $("#protocol").value.trim();
    let protocol = null;
    if (source) {
      try {
        protocol = JSON.parse(source);
      } catch (err) {
        showErrors([{ path: "protocol", message: `not JSON: ${err.message}` }]);
        return;
      }
    }
    const exclude = form.exclude.value.split(",").map((s) => s.trim()).filter(Boolean);
    const body = { slug: form.slug.value.trim(), kind: form.kind.value, protocol, exclude_studies: exclude };
    if (form.title.value.trim()) body.title = form.title.value.trim();
    try {
      await call("POST", "/api/admin/studies", body);
    } catch (err) {
      if (!(err instanceof ApiError)) throw err;
      const list = problems(err);
      showErrors(list);
      const at = list[0].path?.startsWith("protocol.") ? locate(source, list[0].path) : null;
      if (at) {
        $("#protocol").focus();
        $("#protocol").setSelectionRange(...at);
      }
      return;
    }
    showErrors([]);
    form.hidden = true;
    form.reset();
    await refresh(body.slug);
  });
}

export async function show(_where, { me, banner }) {
  const admin = me.role === "admin";
  $("#new-study").hidden = !admin;
  if (!admin) $("#create").hidden = true;
  const refresh = async (fresh) => {
    const list = await call("GET", "/api/admin/studies");
    $("#studies-empty").hidden = list.length > 0;
    $("#studies tbody").replaceChildren(...list.map((s) => {
      const median = el("td", { className: "n", data: { median: "" } }, "…");
      medianToComplete(s).then((m) => { median.textContent = seconds(m); }, () => { median.textContent = "–"; });
      return el("tr", { data: { slug: s.slug, status: s.status }, className: s.slug === fresh ? "fresh" : "" },
        el("td", {}, el("a", { href: `#s/${s.slug}/links`, className: "slug" }, s.slug), el("div", { className: "muted" }, s.title)),
        el("td", {}, s.kind),
        el("td", {}, el("span", { className: `status ${s.status}` }, s.status)),
        el("td", {}, countsCell(s.counts)),
        median,
        el("td", {}, actionsCell(s, refresh, banner, admin)));
    }));
  };
  if (!wired) {
    wire(refresh);
    wired = true;
  }
  await refresh();
}
