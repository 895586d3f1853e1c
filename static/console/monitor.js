// 3. Monitor: the study's numbers and the participants now in it, kept fresh by the server's event stream
// (GET .../events, read with fetch so it carries the Bearer header; each event is a whole monitor, as
// GET .../monitor answers), with no reload. Balance per cohort and condition, who is in and where, who
// dropped out, the comprehension failures and the questionnaire answers; the audit log below.

import { call, events } from "./api.js";
import { $, ago, el, fillTable, seconds } from "./dom.js";

const COUNTS = ["started", "completed", "active", "abandoned"];
let stop = null, slug = null, last = null, ticker = 0, version = 0;

const pick = (o, ...keys) => keys.map((k) => o?.[k]).find((v) => v !== undefined);
const short = (id) => (typeof id === "string" && id.length > 12 ? id.slice(0, 8) : id);

function participantCell(id) {
  if (!id) return "–";
  return el("a", { href: `#s/${slug}/p/${id}`, className: "pid", data: { participant: id }, title: id }, short(id));
}

/** Where a participant is: the screen or phase, trial k of n, the live session's step (a link to watch it). */
function where(p) {
  const parts = [];
  const screen = pick(p, "screen", "phase", "where");
  if (screen) parts.push(String(screen));
  const k = pick(p, "trial", "trial_index", "trials_done"), n = pick(p, "trials", "n_trials", "trials_total");
  if (k !== undefined && k !== null) parts.push(n ? `trial ${k} of ${n}` : `trial ${k}`);
  const step = pick(p, "live_step", "step");
  if (step !== undefined && step !== null) parts.push(`step ${step}`);
  const text = parts.join(" · ") || "–";
  const session = pick(p, "live_session_id", "session_id");
  if (!session) return text;
  return el("span", {}, `${text} `, el("a", { href: `#s/${slug}/watch/${session}`, data: { watch: session } }, "watch"));
}

function numbers(m) {
  const totals = Object.fromEntries(COUNTS.map((k) => [k, 0]));
  for (const byCondition of Object.values(m.counts ?? {})) {
    for (const n of Object.values(byCondition)) for (const k of COUNTS) totals[k] += n[k] ?? 0;
  }
  const dropped = pick(m, "dropped_count", "n_dropped") ?? (m.dropped ?? []).length;
  const items = [...COUNTS.map((k) => [k, totals[k]]), ["in now", (m.present ?? []).length], ["dropped out", dropped],
                 ["median time to complete", seconds(pick(m, "median_seconds", "median_time_to_complete", "median_seconds_to_complete"))]];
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
    participantCell(p.participant_id), pick(p, "condition", "algorithm") ?? "–", p.cohort ?? "–", where(p),
    el("span", { className: "ago", data: { seen: pick(p, "last_seen", "last_seen_at") ?? "" } }, ago(pick(p, "last_seen", "last_seen_at"))),
  ]), { rowData: (i) => ({ participant: list[i].participant_id, dropped: dropped ? "yes" : "no",
                           trial: pick(list[i], "trial", "trial_index", "trials_done") ?? "" }) });
}

/** A table of rows (objects) with these columns first, then any others the server sent. */
function rowsTable(table, rows, first) {
  const columns = [...new Set([...first.filter((c) => rows.some((r) => c in r)), ...rows.flatMap((r) => Object.keys(r))])]
    .filter((c) => c !== "study");
  fillTable(table, columns.map((c) => c.replaceAll("_", " ")), rows.map((r) => columns.map((c) => {
    const v = r[c];
    if (c === "participant_id") return participantCell(v);
    if (v === null || v === undefined || v === "") return "–";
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
  rowsTable($("#failures"), pick(m, "comprehension_failures", "failures") ?? [], ["participant_id", "attempt", "item", "answer", "at"]);
  rowsTable($("#answers"), pick(m, "questionnaire", "questionnaire_answers", "answers") ?? [], ["participant_id", "item", "answer"]);
  $("#monitor-updated").textContent = new Date().toLocaleTimeString();
  document.body.dataset.monitorVersion = String(version);
}

async function audit() {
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
    onEvent: (m) => { if (m && (m.counts || m.present)) render(m); },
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
