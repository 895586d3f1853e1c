// The participant's page: consent -> instructions -> examples -> practice -> prior -> training -> debrief.
// The server decides which trial comes next; this page only remembers its token and
// which introductory screen it was on, so a reload lands exactly where the participant was.

import { ApiError, call } from "./api.js";
import { Grid } from "./grid.js";

const $ = (sel) => document.querySelector(sel);
const PRE_TRIAL = ["instructions", "examples", "tutorial-intro"];
const ANCHORS = [[-50, "mild electric shock"], [-25, "scold"], [0, "do nothing"], [25, "praise"], [50, "treat"]];

let study;          // GET /api/study
let ctx;            // platform ids from the URL
let saved = null;   // {participant_id, token, condition, prior_label, screen, priorShown}
let trialGrid;
let shownEpisode = null;

// ---------- platform and local state ----------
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

const storageKey = () => `coachlab:${ctx.platform}:${ctx.worker_id ?? "direct"}`;
const load = () => JSON.parse(localStorage.getItem(storageKey()) || "null");
function save(patch) {
  saved = { ...saved, ...patch };
  localStorage.setItem(storageKey(), JSON.stringify(saved));
}

// ---------- screens ----------
function show(name) {
  document.querySelectorAll(".screen").forEach((s) => { s.hidden = s.id !== `screen-${name}`; });
  document.body.dataset.screen = name;
  window.scrollTo(0, 0);
}

function goTo(name) {
  if (PRE_TRIAL.includes(name)) save({ screen: name });
  if (name === "examples") playExamples();
  if (name === "trial") {
    if (saved.screen === "prior") save({ priorShown: true });
    save({ screen: "trial" });
    return nextTrial();
  }
  show(name);
}

function blocked(title, text) {
  $("#blocked-title").textContent = title;
  $("#blocked-text").textContent = text;
  show("blocked");
}

// ---------- registration ----------
async function register() {
  const body = { platform: ctx.platform };
  for (const k of ["worker_id", "assignment_id", "hit_id", "study_id", "session_id"]) if (ctx[k]) body[k] = ctx[k];
  $("#consent").disabled = true;
  try {
    const { data } = await call("POST", "/api/participants", { body, token: saved?.token });
    save({ ...data, screen: saved?.screen ?? "instructions" });
    return PRE_TRIAL.includes(saved.screen) ? goTo(saved.screen) : nextTrial();
  } catch (err) {
    $("#consent").disabled = false;
    if (err instanceof ApiError && err.status === 409) return blocked("You have already taken part",
      "Each person can take part in this study once. Thank you for your interest!");
    $("#consent-error").textContent = `Could not start: ${err.message}`;
    $("#consent-error").hidden = false;
  }
}

// ---------- examples ----------
function playExamples() {
  const box = $("#examples");
  box.replaceChildren();
  for (const name of study.example_order) {
    const figure = document.createElement("figure");
    figure.className = "example";
    figure.innerHTML = `<figcaption>A <strong>${name}</strong> dog</figcaption><div class="grid-slot"></div>`;
    box.append(figure);
    new Grid(figure.querySelector(".grid-slot"), study.layout).walk(study.examples[name]);
  }
}

// ---------- trials ----------
const slider = $("#slider");
let answer = null; // {trial, shownAt, touched}

function sliderValue() { return Math.round(Number(slider.value) * 10) / 10; }

function showValue() {
  const v = sliderValue();
  const [, label] = ANCHORS.reduce((best, a) => (Math.abs(a[0] - v) < Math.abs(best[0] - v) ? a : best));
  $("#slider-value").textContent = `${v > 0 ? "+" : ""}${v} · ${label}`;
}

function setSlider(v) {
  slider.value = String(Math.max(study.slider_min, Math.min(study.slider_max, v)));
  if (answer) answer.touched = true;
  showValue();
}

function progressText(t) {
  if (t.phase === "tutorial") return `Practice · move ${t.step + 1}`;
  return `Walk ${t.episode} of ${study.final_episode} · move ${t.step + 1}`;
}

async function nextTrial() {
  const { data: t } = await call("GET", `/api/participants/${saved.participant_id}/trial`, { token: saved.token });
  if (t.phase === "done") return finish(t.completion_code);
  if (t.phase === "training" && !saved.priorShown) {
    save({ screen: "prior" });
    $("#prior-label").textContent = saved.prior_label;
    return show("prior");
  }
  show("trial");
  $("#progress").hidden = false;
  $("#progress").textContent = `${t.index + 1} / ${t.total}`;
  $("#trial-title").textContent = progressText(t);
  $("#trial-status").textContent = t.phase === "tutorial" ? "Practice: try the slider." : "";
  if (t.episode !== shownEpisode) {
    trialGrid = new Grid(document.querySelector('[data-grid="trial"]'), study.layout);
    shownEpisode = t.episode;
  }
  answer = null;
  slider.disabled = true;
  $("#submit").disabled = true;
  slider.value = "0";
  showValue();
  await trialGrid.move(t.state, t.next_state);
  answer = { trial: t, shownAt: performance.now(), touched: false };
  document.body.dataset.awaiting = "answer"; // a hook for tests and for styling
  slider.disabled = false;
  $("#submit").disabled = false;
  slider.focus({ preventScroll: true });
}

async function submitAnswer() {
  if (!answer || $("#submit").disabled) return;
  const { trial, shownAt, touched } = answer;
  const body = { episode: trial.episode, step: trial.step, value: sliderValue(), touched,
                 client_ms: Math.round(performance.now() - shownAt) };
  slider.disabled = true;
  $("#submit").disabled = true;
  delete document.body.dataset.awaiting;
  $("#trial-status").textContent = "Saving…";
  try {
    await call("POST", `/api/participants/${saved.participant_id}/responses`, {
      body, token: saved.token,
      onRetry: () => { $("#trial-status").textContent = "Connection problem: retrying, your answer is kept…"; },
    });
  } catch (err) {
    if (!(err instanceof ApiError && err.status === 409)) throw err; // 409: already answered elsewhere; resync
  }
  return nextTrial();
}

// ---------- the end ----------
function finish(code) {
  save({ screen: "done" });
  $("#progress").hidden = true;
  $("#completion-code").textContent = code;
  show("done");
  if (ctx.platform === "mturk" && ctx.turkSubmitTo) {
    const form = $("#mturk-form");
    form.action = `${ctx.turkSubmitTo.replace(/\/$/, "")}/mturk/externalSubmit`;
    form.assignmentId.value = ctx.assignment_id;
    form.completion_code.value = code;
    form.hidden = false;
  } else if (ctx.platform === "prolific" && study.prolific_completion_url) {
    $("#prolific-link").href = study.prolific_completion_url;
    $("#prolific-note").hidden = false;
    setTimeout(() => location.assign(study.prolific_completion_url), 3000);
  }
}

// ---------- wiring ----------
function buildTicks() {
  const span = study.slider_max - study.slider_min;
  $("#ticks").replaceChildren(...Object.entries(study.slider_labels).map(([v, text]) => {
    const li = document.createElement("li");
    li.style.left = `${((Number(v) - study.slider_min) / span) * 100}%`;
    li.innerHTML = `<span class="tick-value">${Number(v) > 0 ? "+" : ""}${v}</span><span class="tick-text">${text}</span>`;
    return li;
  }));
}

function wire() {
  document.querySelectorAll("[data-next]").forEach((b) => b.addEventListener("click", () => goTo(b.dataset.next)));
  $("#consent").addEventListener("click", register);
  $("#replay").addEventListener("click", playExamples);
  slider.addEventListener("input", () => { if (answer) answer.touched = true; showValue(); });
  slider.addEventListener("keydown", (e) => {
    const steps = { ArrowLeft: -1, ArrowDown: -1, ArrowRight: 1, ArrowUp: 1, PageDown: -10, PageUp: 10 };
    if (e.key in steps) { e.preventDefault(); setSlider(sliderValue() + steps[e.key] * (e.shiftKey ? 5 : 1)); }
    else if (e.key === "Home") { e.preventDefault(); setSlider(study.slider_min); }
    else if (e.key === "End") { e.preventDefault(); setSlider(study.slider_max); }
  });
  $("#answer").addEventListener("submit", (e) => { e.preventDefault(); submitAnswer(); });
  document.addEventListener("keydown", (e) => {
    if (e.key === "Enter" && document.body.dataset.screen === "trial" && e.target !== $("#submit")) {
      e.preventDefault();
      submitAnswer();
    }
  });
}

async function main() {
  study = (await call("GET", "/api/study")).data;
  ctx = platformFromUrl();
  buildTicks();
  wire();
  new Grid(document.querySelector('[data-grid="instructions"]'), study.layout);
  if (ctx.preview) {
    $("#preview-banner").hidden = false;
    $("#consent").disabled = true;
    $("#consent").textContent = "Accept the HIT to start";
    return show("consent");
  }
  saved = load();
  if (!saved) return show("consent");
  if (saved.screen === "done" || saved.screen === "trial" || saved.screen === "prior") {
    if (ctx.platform !== "direct") await register(); // confirms the token; resumes with 200
    else await nextTrial().catch((err) => {
      if (err instanceof ApiError && err.status === 401) { localStorage.removeItem(storageKey()); saved = null; show("consent"); }
      else throw err;
    });
    return;
  }
  goTo(saved.screen);
}

main().catch((err) => blocked("Something went wrong", `Please reload the page. (${err.message})`));
