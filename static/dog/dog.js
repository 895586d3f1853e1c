// The participant's page: consent -> instructions -> check -> examples -> practice -> prior -> training
// -> questionnaire -> debrief. The server decides which trial comes next; the page keeps only its token
// and which introductory screen it was on, so a reload lands exactly where the participant was.

import { ApiError, call, newToken, studySlug } from "./api.js";
import { Grid } from "./grid.js";
import { enterFromPlatform, explain, notStarted, platformFromUrl, refused, registration, showCompletion } from "./platform.js";
import { Examples } from "./examples.js";
import { Slider } from "./slider.js";
import { show, showError } from "./screens.js";
import { storage } from "./storage.js";
import { buildCheck, buildQuestionnaire, checkAnswers, fillTexts, questionnaireAnswers } from "./texts.js";

const $ = (sel) => document.querySelector(sel);
const PRE_TRIAL = ["instructions", "comprehension", "examples", "tutorial-intro"];

let study;          // GET /api/study
let ctx;            // platform ids from the URL
let store;          // this participant's saved state: {participant_id, token, prior_label, screen, priorShown, ...}
let slider;
let examples;
let trialGrid;
let shownEpisode = null;
let busy = false;   // one screen change at a time (double clicks, held keys)

// ---------- screens and errors: screens.js ----------
/** Run a screen change; any failure ends in a sentence saying what to do, never a silent stall. */
async function guarded(action) {
  if (busy) return;
  busy = true;
  try {
    await action();
  } catch (err) {
    if (err instanceof ApiError && err.status === 401) store.clear();
    showError(explain(err, { contact: study?.texts.consent.contact ?? "the study's listing", saved: (store?.get().answered ?? 0) > 0 }));
  } finally {
    busy = false;
  }
}

async function goTo(name) {
  if (name === "comprehension" && !study.texts.comprehension) name = "examples";
  if (PRE_TRIAL.includes(name)) store.save({ screen: name });
  if (name === "instructions") $("#instructions-retry").hidden = !store.get().checkFailed;
  if (name === "examples") examples.play();
  else examples.stop();
  if (name === "trial") {
    if (store.get().screen === "prior") store.save({ priorShown: true });
    store.save({ screen: "trial" });
    return held ? showNext(held) : nextTrial();
  }
  show(name);
}

// ---------- registration ----------
async function register() {
  if (!store.get().token) store.save({ token: newToken() });
  try {
    const path = studySlug ? `/api/studies/${studySlug}/participants` : "/api/participants";
    const { data } = await call("POST", path, { body: registration(ctx), token: store.get().token });
    store.save({ ...data, screen: store.get().screen ?? "instructions" });
  } catch (err) {
    if (refused(err, ctx)) return;
    throw err;
  }
  const { screen } = store.get();
  return PRE_TRIAL.includes(screen) ? goTo(screen) : nextTrial();
}

/** Before consent: a worker who took part already (say, on another assignment) is told so now. */

// ---------- comprehension check ----------
async function submitCheck() {
  const answers = checkAnswers(study.texts.comprehension);
  let attempt = (store.get().checkAttempts ?? 0) + 1;
  let data;
  for (;;) {
    try {
      ({ data } = await call("POST", `/api/participants/${store.get().participant_id}/comprehension`,
                             { body: { attempt, answers }, token: store.get().token }));
      break;
    } catch (err) {  // 409: this attempt was stored before a reload lost our count; take the next one
      if (!(err instanceof ApiError && err.status === 409) || attempt > 50) throw err;
      attempt += 1;
    }
  }
  store.save({ checkAttempts: attempt, checkFailed: !data.passed });
  $("#check").reset();
  return goTo(data.passed ? "examples" : "instructions");
}

// ---------- trials ----------
let answer = null; // {trial, shownAt}
let held = null;   // the trial served while the prior screen is up

function describe(t) {
  const where = t.reaches_goal ? ", reaching the goal" : t.enters_green ? ", onto a green square" : "";
  return `The dog moved ${t.action}${where}.`;
}

async function showMove(t) {
  $("#replay-move").disabled = true;
  await trialGrid.move(t.state, t.next_state);
  $("#replay-move").disabled = false;
}

/** Ask the server what comes now: on load, after a reload, after the questionnaire, or when an answer's reply
 *  cannot say (409: answered in another tab). An answer's own reply carries what comes next (showNext). */
async function nextTrial() {
  const { data: t } = await call("GET", `/api/participants/${store.get().participant_id}/trial`, { token: store.get().token });
  return showNext(t);
}

/** Show what the server served: a trial, the questionnaire or the completion code. */
async function showNext(t) {
  if (t.phase === "done") return finish(t);
  if (t.phase === "questionnaire") return show("questionnaire");
  if (t.phase === "training" && !store.get().priorShown) {
    held = t; // shown once the participant has read the prior
    store.save({ screen: "prior" });
    $("#prior-label").textContent = store.get().prior_label;
    $("#progress").hidden = true;
    return show("prior");
  }
  held = null;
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
  slider.enabled = false;
  $("#submit").disabled = true;
  slider.reset();
  $("#move-text").textContent = "Watch the dog's move…";
  await showMove(t);
  $("#move-text").textContent = describe(t);
  answer = { trial: t, shownAt: performance.now() };
  document.body.dataset.awaiting = "answer"; // a hook for tests and styling
  slider.enabled = true;
  $("#submit").disabled = false;
  slider.input.focus({ preventScroll: true });
}

async function submitAnswer() {
  if (!answer || $("#submit").disabled) return;
  const { trial, shownAt } = answer;
  const body = { episode: trial.episode, step: trial.step, value: slider.value, touched: slider.touched,
                 client_ms: Math.round(performance.now() - shownAt) };
  answer = null;
  slider.enabled = false;
  $("#submit").disabled = true;
  $("#replay-move").disabled = true;
  delete document.body.dataset.awaiting;
  $("#trial-status").textContent = "Saving…";
  let next = null;
  try {
    ({ data: { next } } = await call("POST", `/api/participants/${store.get().participant_id}/responses`, {
      body, token: store.get().token,
      onRetry: () => { $("#trial-status").textContent = "Connection problem: retrying, your answer is kept…"; },
    }));
    store.save({ answered: trial.index + 1 });
  } catch (err) {
    if (!(err instanceof ApiError && err.status === 409)) { // 409: answered already (another tab); resync
      $("#trial-status").textContent = ""; // the banner says what happened: not "Saving…" beneath it
      throw err;
    }
  }
  return next ? showNext(next) : nextTrial(); // the reply (201, or 200 for a retry) carries what comes next
}

async function submitQuestionnaire() {
  await call("POST", `/api/participants/${store.get().participant_id}/questionnaire`,
             { body: { answers: questionnaireAnswers(study.texts.questionnaire) }, token: store.get().token });
  return nextTrial();
}

// ---------- the end ----------
function finish(done) {
  store.save({ screen: "done" });
  $("#progress").hidden = true;
  show("done");
  showCompletion(ctx, done, study.texts.debrief.code_note);
}

// ---------- wiring ----------
function wire() {
  document.querySelectorAll("[data-next]").forEach((b) => b.addEventListener("click", () => guarded(() => goTo(b.dataset.next))));
  $("#instructions-next").addEventListener("click", () => guarded(() => goTo("comprehension")));
  $("#consent").addEventListener("click", () => guarded(register));
  $("#error-reload").addEventListener("click", () => location.reload());
  $("#replay-move").addEventListener("click", () => { if (answer) showMove(answer.trial); });
  $("#answer").addEventListener("submit", (e) => { e.preventDefault(); guarded(submitAnswer); });
  $("#check").addEventListener("submit", (e) => { e.preventDefault(); guarded(submitCheck); });
  $("#questionnaire").addEventListener("submit", (e) => { e.preventDefault(); guarded(submitQuestionnaire); });
  document.addEventListener("keydown", (e) => {
    if (e.key === "Enter" && !e.repeat && document.body.dataset.screen === "trial" && e.target !== $("#submit")) {
      e.preventDefault();
      guarded(submitAnswer);
    }
  });
}

async function start() {
  if (await enterFromPlatform(ctx, store, register)) return;
  const { screen, participant_id } = store.get();
  if (!participant_id) return show("consent");
  if (PRE_TRIAL.includes(screen)) return goTo(screen);
  return nextTrial();
}

async function main() {
  study = (await call("GET", studySlug ? `/api/studies/${studySlug}` : "/api/study")).data;
  ctx = platformFromUrl();
  store = storage(`coachlab:${studySlug ? `s:${studySlug}:` : ""}${ctx.platform}:${ctx.worker_id ?? "direct"}`);
  if (!store.persistent) $("#storage-warning").hidden = false;
  fillTexts(study.texts);
  if (study.texts.comprehension) buildCheck(study.texts.comprehension);
  if (study.texts.questionnaire) buildQuestionnaire(study.texts.questionnaire);
  slider = new Slider($("#slider"), $("#ticks"), $("#slider-value"),
                      { min: study.slider_min, max: study.slider_max, labels: study.slider_labels });
  examples = new Examples($("#examples"), study);
  wire();
  $("#walks").textContent = String(study.final_episode);
  new Grid(document.querySelector('[data-grid="instructions"]'), study.layout,
           "The grid: the dog starts left of the green squares; the yellow goal is on the right");
  if (notStarted(study)) return;
  return guarded(start);
}

main().catch(() => showError("The study could not load. Please check your connection and reload the page."));
