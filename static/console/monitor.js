// 3. Monitor: the study's numbers and the participants now in it, kept fresh by the server's event stream
// (GET .../events, read with fetch so it carries the Bearer header; each event is a whole monitor, as
// GET .../monitor answers), with no reload. Balance per cohort and condition, who is in and where, who
// dropped out, the comprehension failures and the questionnaire answers; the audit log below.

import { call, events } from "./api.js";
import { $, ago, el, fillTable, seconds, when } from "./dom.js";

const COUNTS = ["started", "completed", "active", "abandoned"];
let stop = null, slug = null, last = null, ticker = 0, version = 0, audited = 0;

/** How many rows a table holds: the server sends the newest 200 and says whether there are more. */
const count = (shown, more) => (more ? `the newest ${shown.length} (the export has every one)` : String(shown.length));
const short = (id) => (typeof id === "string" && id.length > 12 ? id.slice(0, 8) : id);

function participantCell(id) {
  if (!id) return "–";
  return el("a", { href: `#s/${slug}/p/${id}`, className: "pid", data: { participant: id }, title: id }, short(id));
}

/** Where a participant is: the screen or phase, trial k of n, the live session's step (a link to watch it). */
function where(p) {
  const parts = [p.screen, p.phase && p.phase !== p.screen ? p.phase : null].filter(Boolean).map(String);
  if (p.trial !== undefined && p.trial !== null) parts.push(p.trials ? `trial ${p.trial} of ${p.trials}` : `trial ${p.trial}`);
  if (p.live_step !== undefined && p.live_step !== null) parts.push(`step ${p.live_step}`);
  const text = parts.join(" · ") || "–";
  if (!p.live_session_id) return text;
  return el("span", {}, `${text} `, el("a", { href: `#s/${slug}/watch/${p.live_session_id}`, data: { watch: p.live_session_id } }, "watch"));
}

function numbers(m) {
  const totals = Object.fromEntries(COUNTS.map((k) => [k, 0]));
  for (const byCondition of Object.values(m.counts ?? {})) {
    for (const n of Object.values(byCondition)) for (const k of COUNTS) totals[k] += n[k] ?? 0;
  }
  const dropped = m.dropped_count ?? (m.dropped ?? []).length;
  const items = [...COUNTS.map((k) => [k, totals[k]]), ["in now", (m.present ?? []).length], ["dropped out", dropped],
                 ["median time to complete", seconds(m.median_seconds)]];
  $("#monitor-numbers").replaceChildren(...items.map(([k, v]) =>
    el("div", { className: "number card", data: { number: k } }, el("strong", {}, String(v)), el("span", { className: "muted" }, k))));
}

function balance(m) {
  const rows = Object.entries(m.counts ?? {}).flatMap(([cohort, byCondition]) =>
    Object.entries(byCondition).map(([condition, n]) => ({ cohort, condition, n })));
  fillTable($("#balance"), ["cohort", "condition", ...COUNTS], rows.map(({ cohort, condition, n }) =>
    [cohort, condition, ...COUNTS.map((k) => n[k] ?? 0)]), { rowData: (i) => ({ cohort: rows[i].cohort, condition: rows[i].condition }) });
}

function people(table, list, { dropped }) {
  fillTable(table, ["participant", "condition", "cohort", "where", "last seen"], list.map((p) => [
    participantCell(p.participant_id), p.condition ?? "–", p.cohort ?? "–", where(p),
    el("span", { className: "ago", data: { seen: p.last_seen ?? "" } }, ago(p.last_seen)),
  ]), { rowData: (i) => ({ participant: list[i].participant_id, dropped: dropped ? "yes" : "no",
                           trial: list[i].trial ?? "", step: list[i].live_step ?? "" }) });
}

/** A table of rows (objects) with these columns first, then any others the server sent. */
function rowsTable(table, rows, first) {
  const columns = [...new Set([...first.filter((c) => rows.some((r) => c in r)), ...rows.flatMap((r) => Object.keys(r))])]
    .filter((c) => c !== "study" && rows.some((r) => r[c] !== null && r[c] !== undefined));
  fillTable(table, columns.map((c) => c.replaceAll("_", " ")), rows.map((r) => columns.map((c) => {
    const v = r[c];
    if (c === "participant_id") return participantCell(v);
    if (v === null || v === undefined || v === "") return "–";
    if (c === "at") return when(v);
    return typeof v === "object" ? JSON.stringify(v) : v;
  })));
}

function render(m) {
  last = m;
  version += 1;
  numbers(m);
  balance(m);
  const present = m.present ?? [];
  people($("#present"), present, { dropped: false });
  $("#present-empty").hidden = present.length > 0;
  people($("#dropped"), m.dropped ?? [], { dropped: true });
  $("#dropped-note").textContent = `${m.dropped_count ?? 0}: not finished and not seen for ${m.inactive_minutes} minutes`;
  rowsTable($("#failures"), m.comprehension_failures ?? [], ["participant_id", "attempt", "item", "answer", "at"]);
  rowsTable($("#answers"), m.questionnaire ?? [], ["participant_id", "item", "answer", "at"]);
  $("#failures-count").textContent = count(m.comprehension_failures ?? [], m.comprehension_failures_more);
  $("#answers-count").textContent = count(m.questionnaire ?? [], m.questionnaire_more);
  $("#monitor-updated").textContent = new Date().toLocaleTimeString();
  document.body.dataset.monitorVersion = String(version);
}

async function audit() {
  audited = performance.now();
  const rows = await call("GET", `/api/admin/studies/${slug}/audit`);
  rowsTable($("#audit"), rows.map((r) => ({ at: r.at, actor: r.actor, action: r.action, detail: r.detail })), ["at", "actor", "action", "detail"]);
}

export async function show(where) {
  hide();
  slug = where.slug;
  version = 0;
  $("#monitor-title").textContent = `Monitor · ${slug}`;
  $("#monitor-state").textContent = "connecting…";
  render(await call("GET", `/api/admin/studies/${slug}/monitor`));
  await audit();
  stop = events(`/api/admin/studies/${slug}/events`, {
    onEvent: (m) => {
      if (!m?.counts) return;
      render(m);
      if (performance.now() - audited > 5000) audit().catch(() => {}); // the log, at most every 5 s
    },
    onState: (state, err) => {
      document.body.dataset.monitor = state;
      $("#monitor-state").textContent = state === "open" ? "live" : state === "retrying" ? "reconnecting…"
        : `stopped: ${err?.message ?? "the stream closed"}`;
    },
  });
  ticker = setInterval(() => { // "last seen" ages while nothing else changes
    for (const span of document.querySelectorAll("#view-monitor .ago")) span.textContent = ago(span.dataset.seen);
  }, 5000);
}

export function hide() {
  stop?.();
  stop = null;
  clearInterval(ticker);
  last = null;
}

export const latest = () => last;
