// The participant's page: consent -> instructions -> examples -> practice -> prior -> training -> debrief.
// The server decides which trial comes next; the page keeps only its token and which
// introductory screen it was on, so a reload lands exactly where the participant was.

import { ApiError, call } from "./api.js";
import { Grid } from "./grid.js";
import { storage } from "./storage.js";

const $ = (sel) => document.querySelector(sel);
const PRE_TRIAL = ["instructions", "examples", "tutorial-intro"];
const MTURK_HOSTS = ["https://www.mturk.com", "https://workersandbox.mturk.com"];

let study;          // GET /api/study
let ctx;            // platform ids from the URL
let store;          // this participant's saved state: {participant_id, token, prior_label, screen, priorShown}
let trialGrid;
let shownEpisode = null;
let busy = false;   // one screen change at a time (double clicks, held keys)

// ---------- platform and identity ----------
function platformFromUrl() {
  const q = new URLSearchParams(location.search);
  if (q.has("assignmentId") || q.has("workerId") || q.has("turkSubmitTo")) {
    return {
      platform: "mturk", worker_id: q.get("workerId"), assignment_id: q.get("assignmentId"),
      hit_id: q.get("hitId"), turkSubmitTo: q.get("turkSubmitTo"),
      preview: q.get("assignmentId") === "ASSIGNMENT_ID_NOT_AVAILABLE" || !q.get("workerId"),
    };
  }
  if (q.has("PROLIFIC_PID")) {
    return { platform: "prolific", worker_id: q.get("PROLIFIC_PID"), study_id: q.get("STUDY_ID"),
             session_id: q.get("SESSION_ID"), preview: false };
  }
  return { platform: "direct", worker_id: null, preview: false };
}

function newToken() {
  // made here and saved before the first request, so a lost answer to it can be retried
  const bytes = crypto.getRandomValues(new Uint8Array(32));
  return btoa(String.fromCharCode(...bytes)).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, "");
}

// ---------- screens and errors ----------
function show(name) {
  document.querySelectorAll(".screen").forEach((s) => { s.hidden = s.id !== `screen-${name}`; });
  document.body.dataset.screen = name;
  window.scrollTo(0, 0);
  $(`#screen-${name} h2`)?.focus({ preventScroll: true });
}

function showError(message) {
  $("#error-text").textContent = message;
  $("#error-banner").hidden = false;
}

function blocked(title, text) {
  $("#blocked-title").textContent = title;
  $("#blocked-text").textContent = text;
  show("blocked");
}

/** Run a screen change; any failure ends in a visible message, never a silent stall. */
async function guarded(action) {
  if (busy) return;
  busy = true;
  try {
    await action();
  } catch (err) {
    if (err instanceof ApiError && err.status === 401) {
      store.clear();
      showError("This session is no longer valid. Reload the page to start again.");
    } else {
      showError(`Something went wrong: ${err.message}. Your answers so far are saved.`);
    }
  } finally {
    busy = false;
  }
}

async function goTo(name) {
  if (PRE_TRIAL.includes(name)) store.save({ screen: name });
  if (name === "examples") playExamples();
  if (name === "trial") {
    if (store.get().screen === "prior") store.save({ priorShown: true });
    store.save({ screen: "trial" });
    return nextTrial();
  }
  show(name);
}

// ---------- registration ----------
async function register() {
  const body = { platform: ctx.platform };
  for (const k of ["worker_id", "assignment_id", "hit_id", "study_id", "session_id"]) if (ctx[k]) body[k] = ctx[k];
  if (!store.get().token) store.save({ token: newToken() });
  try {
    const { data } = await call("POST", "/api/participants", { body, token: store.get().token });
    store.save({ ...data, screen: store.get().screen ?? "instructions" });
  } catch (err) {
    if (err instanceof ApiError && err.status === 409) {
      store.clear();
      return blocked("You have already taken part", "Each person can take part in this study once. Thank you for your interest!");
    }
    throw err;
  }
  const { screen } = store.get();
  return PRE_TRIAL.includes(screen) ? goTo(screen) : nextTrial();
}

// ---------- examples ----------
function playExamples() {
  const box = $("#examples");
  box.replaceChildren();
  for (const name of study.example_order) {
    const figure = document.createElement("figure");
    figure.className = "example";
    const caption = document.createElement("figcaption");
    caption.append(/^[aeiou]/i.test(name) ? "An " : "A ", Object.assign(document.createElement("strong"), { textContent: name }), " dog");
    const slot = Object.assign(document.createElement("div"), { className: "grid-slot" });
    figure.append(caption, slot);
    box.append(figure);
    new Grid(slot, study.layout, `An example of a ${name} dog walking to the goal`).walk(study.examples[name]);
  }
}

// ---------- trials ----------
const slider = $("#slider");
let answer = null; // {trial, shownAt, touched}

function sliderValue() { return Math.round(Number(slider.value) * 10) / 10; }

function nearestLabel(v) {
  const anchors = Object.entries(study.slider_labels).map(([k, text]) => [Number(k), text]);
  return anchors.reduce((best, a) => (Math.abs(a[0] - v) < Math.abs(best[0] - v) ? a : best))[1];
}

function showValue() {
  const v = sliderValue();
  const text = `${v > 0 ? "+" : ""}${v} · ${nearestLabel(v)}`;
  $("#slider-value").textContent = text;
  slider.setAttribute("aria-valuetext", text);
}

function setSlider(v) {
  slider.value = String(Math.max(study.slider_min, Math.min(study.slider_max, v)));
  if (answer) answer.touched = true;
  showValue();
}

function describe(t) {
  const where = t.reaches_goal ? ", reaching the goal" : t.enters_green ? ", onto a green square" : "";
  return `The dog moved ${t.action}${where}.`;
}

async function nextTrial() {
  const { data: t } = await call("GET", `/api/participants/${store.get().participant_id}/trial`, { token: store.get().token });
  if (t.phase === "done") return finish(t);
  if (t.phase === "training" && !store.get().priorShown) {
    store.save({ screen: "prior" });
    $("#prior-label").textContent = store.get().prior_label;
    $("#progress").hidden = true;
    return show("prior");
  }
  show("trial");
  $("#progress").hidden = false;
  $("#progress").textContent = `${t.index + 1} / ${t.total}`;
  $("#trial-title").textContent = t.phase === "tutorial" ? `Practice · move ${t.step + 1}`
    : `Walk ${t.episode} of ${study.final_episode} · move ${t.step + 1}`;
  $("#trial-title").focus({ preventScroll: true });
  $("#trial-status").textContent = t.phase === "tutorial" ? "Practice: try the slider." : "";
  if (t.episode !== shownEpisode) {
    trialGrid = new Grid(document.querySelector('[data-grid="trial"]'), study.layout, "The dog on the grid");
    shownEpisode = t.episode;
  }
  answer = null;
  slider.disabled = true;
  $("#submit").disabled = true;
  slider.value = "0";
  showValue();
  await trialGrid.move(t.state, t.next_state);
  $("#move-text").textContent = describe(t);
  answer = { trial: t, shownAt: performance.now(), touched: false };
  document.body.dataset.awaiting = "answer"; // a hook for tests and styling
  slider.disabled = false;
  $("#submit").disabled = false;
  slider.focus({ preventScroll: true });
}

async function submitAnswer() {
  if (!answer || $("#submit").disabled) return;
  const { trial, shownAt, touched } = answer;
  const body = { episode: trial.episode, step: trial.step, value: sliderValue(), touched,
                 client_ms: Math.round(performance.now() - shownAt) };
  answer = null;
  slider.disabled = true;
  $("#submit").disabled = true;
  delete document.body.dataset.awaiting;
  $("#trial-status").textContent = "Saving…";
  try {
    await call("POST", `/api/participants/${store.get().participant_id}/responses`, {
      body, token: store.get().token,
      onRetry: () => { $("#trial-status").textContent = "Connection problem: retrying, your answer is kept…"; },
    });
  } catch (err) {
    if (!(err instanceof ApiError && err.status === 409)) throw err; // 409: answered already (another tab); resync
  }
  return nextTrial();
}

// ---------- the end ----------
function mturkSubmitUrl() {
  const target = (ctx.turkSubmitTo || "").replace(/\/$/, "");
  return MTURK_HOSTS.includes(target) ? `${target}/mturk/externalSubmit` : null;
}

function finish(done) {
  store.save({ screen: "done" });
  $("#progress").hidden = true;
  $("#completion-code").textContent = done.completion_code;
  show("done");
  const action = ctx.platform === "mturk" ? mturkSubmitUrl() : null;
  if (action) {
    const form = $("#mturk-form");
    form.action = action;
    form.assignmentId.value = ctx.assignment_id;
    form.completion_code.value = done.completion_code;
    form.hidden = false;
    setTimeout(() => form.requestSubmit(), 3000);
  } else if (done.redirect_url) {
    $("#prolific-link").href = done.redirect_url;
    $("#prolific-note").hidden = false;
    setTimeout(() => location.assign(done.redirect_url), 3000);
  }
}

// ---------- wiring ----------
function buildTicks() {
  const span = study.slider_max - study.slider_min;
  $("#ticks").replaceChildren(...Object.entries(study.slider_labels).map(([v, text]) => {
    const li = document.createElement("li");
    li.style.left = `${((Number(v) - study.slider_min) / span) * 100}%`;
    const value = Object.assign(document.createElement("span"), { className: "tick-value", textContent: `${Number(v) > 0 ? "+" : ""}${v}` });
    li.append(value, Object.assign(document.createElement("span"), { className: "tick-text", textContent: text }));
    return li;
  }));
  slider.min = study.slider_min;
  slider.max = study.slider_max;
}

function wire() {
  document.querySelectorAll("[data-next]").forEach((b) => b.addEventListener("click", () => guarded(() => goTo(b.dataset.next))));
  $("#consent").addEventListener("click", () => guarded(register));
  $("#replay").addEventListener("click", playExamples);
  $("#error-reload").addEventListener("click", () => location.reload());
  slider.addEventListener("input", () => { if (answer) answer.touched = true; showValue(); });
  slider.addEventListener("keydown", (e) => {
    const steps = { ArrowLeft: -1, ArrowDown: -1, ArrowRight: 1, ArrowUp: 1, PageDown: -10, PageUp: 10 };
    if (e.key in steps) { e.preventDefault(); setSlider(sliderValue() + steps[e.key] * (e.shiftKey ? 5 : 1)); }
    else if (e.key === "Home") { e.preventDefault(); setSlider(study.slider_min); }
    else if (e.key === "End") { e.preventDefault(); setSlider(study.slider_max); }
  });
  $("#answer").addEventListener("submit", (e) => { e.preventDefault(); guarded(submitAnswer); });
  document.addEventListener("keydown", (e) => {
    if (e.key === "Enter" && !e.repeat && document.body.dataset.screen === "trial" && e.target !== $("#submit")) {
      e.preventDefault();
      guarded(submitAnswer);
    }
  });
}

async function main() {
  study = (await call("GET", "/api/study")).data;
  ctx = platformFromUrl();
  store = storage(`coachlab:${ctx.platform}:${ctx.worker_id ?? "direct"}`);
  if (!store.persistent) $("#storage-warning").hidden = false;
  buildTicks();
  wire();
  $("#walks").textContent = String(study.final_episode);
  new Grid(document.querySelector('[data-grid="instructions"]'), study.layout,
           "The grid: the dog starts left of the green squares; the yellow goal is on the right");
  if (ctx.preview) {  // show the task, register nobody
    $("#preview-banner").hidden = false;
    $("#instructions-next").disabled = true;
    $("#instructions-next").textContent = "Accept the HIT to start";
    return show("instructions");
  }
  const { screen, participant_id } = store.get();
  if (!participant_id) return show("consent");
  if (ctx.platform !== "direct") return guarded(register); // confirms the token (200) and resumes
  if (PRE_TRIAL.includes(screen)) return guarded(() => goTo(screen));
  return guarded(nextTrial);
}

main().catch((err) => showError(`The study could not load: ${err.message}. Please reload the page.`));
