// 6. Replaying a finished (or paused) live session from its timeline (GET .../timeline, computed by the
// server as `coachlab replay` replays the session, so it is exact): a scrubber and 1x / 4x playback over
// every decision, the robot's whole path, and every press marked at the step it was given and at the
// decision the learner credited it to, with that decision's action, the probabilities just before and
// after the update, and how far back the trace reached. The timeline is SVG: one element per press.

import { ArenaView } from "../live/arena.js";
import { ProbBars, setText } from "../live/bars.js";
import { ACTIONS, ACTION_LABELS } from "../live/scene.js";
import { call } from "./api.js";
import { $, clock, el, fillTable } from "./dom.js";

const NS = "http://www.w3.org/2000/svg";
const SPEEDS = [1, 4];
const COLOUR = { 1: "#2e7d32", 4: "#1b5e20", "-1": "#b3261e" };
const LANES = { given: 14, credited: 58, height: 72 };
const sign = (v) => (v > 0 ? `+${v}` : `−${-v}`);
const label = (action) => ACTION_LABELS[ACTIONS.indexOf(action)] ?? action ?? "–";
const pct = (p) => `${(p * 100).toFixed(1)}%`;

let arena = null, bars = null, timeline = null;
let decisions = [], presses = [], byStep = new Map();
let at = 0, playing = false, speed = 1, raf = 0, started = null;

function svg(tag, attrs) {
  const node = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  return node;
}

function setup() {
  const canvas = $("#replay-arena");
  canvas.style.pointerEvents = "none";
  arena = new ArenaView(canvas, { onPlace: () => {} });
  bars = new ProbBars($("#replay-probs"), { label: (name) => `Probability of ${name} at this decision` });
  const slot = $("#replay-slot");
  new ResizeObserver(() => {
    arena.resize(Math.max(100, Math.floor(Math.min(slot.clientWidth, slot.clientHeight || slot.clientWidth))));
    draw();
  }).observe(slot);
  timeline = svg("svg", { id: "replay-svg", role: "img", "aria-label": "Timeline: presses where they were given (top) and the decisions they were credited to (bottom)" });
  $(".timeline-slot").replaceChildren(timeline);
  new ResizeObserver(() => drawTimeline()).observe($(".timeline-slot"));
  $("#replay-scrub").addEventListener("input", (e) => { stop(); go(Number(e.target.value)); });
  $("#replay-play").addEventListener("click", () => (playing ? stop() : play()));
  $("#replay-speed").addEventListener("click", () => {
    speed = SPEEDS[(SPEEDS.indexOf(speed) + 1) % SPEEDS.length];
    $("#replay-speed").setAttribute("aria-pressed", String(speed !== 1));
    setText($("#replay-speed"), speed === 1 ? "4×" : "1×");
    document.body.dataset.replaySpeed = String(speed);
    if (playing) { stop(); play(); }
  });
  timeline.addEventListener("pointerdown", (e) => {
    const box = timeline.getBoundingClientRect();
    stop();
    go(Math.round(((e.clientX - box.left) / box.width) * lastStep()));
  });
  document.body.dataset.replaySpeed = "1";
}

const lastStep = () => (decisions.length ? decisions[decisions.length - 1].step : 0);
const firstStep = () => (decisions.length ? decisions[0].step : 0);
const xOf = (step, width) => (lastStep() ? (step / lastStep()) * width : 0);

/** The decision shown at step `step` (the last decision at or before it). */
function decisionAt(step) {
  let lo = 0, hi = decisions.length - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (decisions[mid].step <= step) lo = mid; else hi = mid - 1;
  }
  return decisions[lo];
}

function frameOf(d) {
  return { step: d.step, t: d.t, robot: d.robot, ball: d.ball ?? null, cylinder: d.cylinder ?? null, action: d.action, probs: d.probs };
}

function drawTimeline() {
  if (!timeline) return;
  const width = Math.max(200, $(".timeline-slot").clientWidth);
  timeline.setAttribute("viewBox", `0 0 ${width} ${LANES.height}`);
  timeline.setAttribute("width", width);
  timeline.setAttribute("height", LANES.height);
  const nodes = [svg("line", { x1: 0, x2: width, y1: LANES.given, y2: LANES.given, class: "lane" }),
                 svg("line", { x1: 0, x2: width, y1: LANES.credited, y2: LANES.credited, class: "lane" })];
  presses.forEach((p, i) => {
    const colour = COLOUR[p.value] ?? "#444";
    const gx = xOf(p.step, width);
    if (p.credited_step !== null && p.credited_step !== undefined) {
      const cx = xOf(p.credited_step, width);
      if (p.reach) nodes.push(svg("rect", { x: xOf(p.reach[0], width), width: Math.max(1, cx - xOf(p.reach[0], width)), y: LANES.credited - 6, height: 12,
                                             fill: colour, "fill-opacity": 0.15, class: "reach", "data-press": i }));
      nodes.push(svg("line", { x1: gx, y1: LANES.given, x2: cx, y2: LANES.credited, stroke: colour, "stroke-opacity": 0.45, class: "link" }));
      nodes.push(svg("circle", { cx, cy: LANES.credited, r: 4, fill: colour, class: "credited", "data-press": i, "data-step": p.credited_step }));
    }
    nodes.push(svg("rect", { x: gx - 1.5, y: LANES.given - 8, width: 3, height: 16, fill: colour, class: "given", "data-press": i, "data-step": p.step }));
  });
  nodes.push(svg("line", { id: "replay-cursor", x1: xOf(at, width), x2: xOf(at, width), y1: 0, y2: LANES.height, class: "cursor" }));
  timeline.replaceChildren(...nodes);
}

/** The press to detail at step `step`: the last one given at or before it (within 3 s of simulated time). */
function pressNear(step) {
  let found = null;
  for (const p of presses) if (p.step <= step && step - p.step <= 90) found = p;
  return found;
}

function showPress(p) {
  const box = $("#replay-press");
  box.hidden = !p;
  if (!p) return;
  const credited = p.credited_step === null || p.credited_step === undefined ? null : byStep.get(p.credited_step);
  const i = credited ? ACTIONS.indexOf(credited.action) : -1;
  box.dataset.step = p.step;
  box.dataset.credited = p.credited_step ?? "";
  box.replaceChildren(
    el("p", {}, el("strong", {}, sign(p.value)), ` given at step ${p.step}`,
      credited ? `, credited to decision ${p.credited_step} (${p.step - p.credited_step} steps earlier): ${label(credited.action)}` : ", not credited"),
    credited && p.probs_before ? el("table", { className: "grid before-after" },
      el("thead", {}, el("tr", {}, el("th", {}, "action"), el("th", {}, "before"), el("th", {}, "after"))),
      el("tbody", {}, ACTIONS.map((a, k) => el("tr", { className: k === i ? "chosen" : "", data: { action: a } },
        el("td", {}, ACTION_LABELS[k]), el("td", { className: "n", data: { when: "before" } }, pct(p.probs_before[k])),
        el("td", { className: "n", data: { when: "after" } }, pct(p.probs_after[k])))))) : null,
    p.reach ? el("p", { className: "muted" }, `The trace reached back to decision ${p.reach[0]} (${p.credited_step - p.reach[0]} decisions before the credited one).`) : null);
}

function draw() {
  if (!decisions.length) return arena?.draw();
  const d = decisionAt(at);
  arena.frame = d.robot ? frameOf(d) : null; // a timeline without poses: the probabilities and presses only
  arena.trail = [];
  arena.draw();
  bars.show(d.probs, d.action);
  setText($("#replay-decision"), String(d.step));
  setText($("#replay-action"), label(d.action));
  setText($("#replay-at"), `step ${at} · ${clock(d.t)}`);
  const cursor = $("#replay-cursor");
  if (cursor) {
    const width = Number(timeline.getAttribute("width"));
    cursor.setAttribute("x1", xOf(at, width));
    cursor.setAttribute("x2", xOf(at, width));
  }
  showPress(pressNear(at));
  document.body.dataset.replayStep = String(at);
}

function go(step) {
  at = Math.max(firstStep(), Math.min(lastStep(), step));
  $("#replay-scrub").value = String(at);
  draw();
}

function play() {
  if (at >= lastStep()) go(firstStep());
  playing = true;
  setText($("#replay-play"), "Pause");
  document.body.dataset.replayPlaying = "true";
  const from = decisionAt(at);
  started = { wall: performance.now(), t: from.t };
  const tick = () => {
    if (!playing) return;
    const t = started.t + ((performance.now() - started.wall) / 1000) * speed;
    let lo = 0, hi = decisions.length - 1; // the last decision at or before simulated time t
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (decisions[mid].t <= t) lo = mid; else hi = mid - 1;
    }
    go(decisions[lo].step);
    if (lo >= decisions.length - 1) return stop();
    raf = requestAnimationFrame(tick);
  };
  raf = requestAnimationFrame(tick);
}

function stop() {
  playing = false;
  cancelAnimationFrame(raf);
  setText($("#replay-play"), "Play");
  document.body.dataset.replayPlaying = "false";
}

function pressTable() {
  fillTable($("#replay-presses"), ["given at step", "press", "credited to decision", "steps back", "action", "P(action) before", "after", "trace reach"],
    presses.map((p) => {
      const c = p.credited_step === null || p.credited_step === undefined ? null : byStep.get(p.credited_step);
      const i = c ? ACTIONS.indexOf(c.action) : -1;
      return [p.step, sign(p.value), c ? p.credited_step : "–", c ? p.step - p.credited_step : "–", c ? label(c.action) : "–",
              i >= 0 && p.probs_before ? pct(p.probs_before[i]) : "–", i >= 0 && p.probs_after ? pct(p.probs_after[i]) : "–",
              p.reach ? `${p.credited_step - p.reach[0]} decisions` : "–"];
    }), { rowData: (k) => ({ press: k, step: presses[k].step, credited: presses[k].credited_step ?? "" }) });
  $("#replay-presses tbody").addEventListener("click", (e) => {
    const row = e.target.closest("tr");
    if (row) { stop(); go(Number(row.dataset.step)); }
  });
}

export async function show({ id }) {
  if (!arena) setup();
  stop();
  const opened = performance.now();
  $("#replay-title").textContent = `Replay of live session ${id}`;
  const data = await call("GET", `/api/admin/live-sessions/${encodeURIComponent(id)}/timeline`);
  const fetched = performance.now();
  decisions = data.decisions;
  presses = data.presses;
  byStep = new Map(decisions.map((d) => [d.step, d]));
  arena.path = decisions.filter((d) => d.robot).map((d) => d.robot);
  arena.marks = presses.flatMap((p) => {
    const given = decisionAt(p.step), credited = byStep.get(p.credited_step);
    const colour = COLOUR[p.value] ?? "#444";
    return [given?.robot && { ...given.robot, colour, ring: true }, credited?.robot && { ...credited.robot, colour, ring: false }].filter(Boolean);
  });
  $("#replay-scrub").min = String(firstStep());
  $("#replay-scrub").max = String(lastStep());
  const duration = decisions.length ? decisions[decisions.length - 1].t : 0;
  setText($("#replay-summary"), `${decisions.length} decisions · ${clock(duration)} · ${presses.length} presses`);
  pressTable();
  drawTimeline();
  go(firstStep());
  const drawn = performance.now();
  document.body.dataset.replayOpenedMs = String(Math.round(drawn - opened));
  document.body.dataset.replayFetchMs = String(Math.round(fetched - opened));
  document.body.dataset.replayDrawMs = String(Math.round(drawn - fetched));
}

export function hide() {
  stop();
}
