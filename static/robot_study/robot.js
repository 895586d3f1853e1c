// The robot study's page: consent -> instructions -> practice -> training -> test -> questionnaire -> debrief.
// The server keeps the phase (GET /api/robot-study/participants/{id}); the page keeps only the token it
// made, whether the instructions were read, and which test episodes were watched, so a reload (or a
// restarted server) lands where the participant was. The platform rules (eligibility before consent, one
// participation per worker across both studies, completion codes) are the dog study's own code.

import { ApiError, call, newToken, studySlug } from "../dog/api.js";
import { enterFromPlatform, explain, notStarted, platformFromUrl, refused, registration, showCompletion } from "../dog/platform.js";
import { show, showError } from "../dog/screens.js";
import { storage } from "../dog/storage.js";
import { buildQuestionnaire, fillTexts, questionnaireAnswers } from "../dog/texts.js";
import { TestPlayback } from "./playback.js";
import { LiveView } from "./session.js";

const $ = (sel) => document.querySelector(sel);
const SPENT_PAUSE_MS = 1500; // "time is up" stays a moment before the page moves on

let study;      // GET /api/robot-study
let ctx;        // platform ids from the URL
let store;      // {participant_id, token, read (instructions), watched: {k: success}}
let state;      // the server's view of this participant
let liveView;
let playback;
let playing = null;
let busy = false;


async function guarded(action) {
  if (busy) return;
  busy = true;
  try {
    await action();
  } catch (err) {
    if (err instanceof ApiError && err.status === 401) store.clear();
    showError(explain(err, { contact: study?.texts.consent.contact ?? "the study's listing", saved: Boolean(state) }));
  } finally {
    busy = false;
  }
}

const me = () => `/api/robot-study/participants/${store.get().participant_id}`;
const api = (method, path, body) => call(method, path, { body, token: store.get().token });

/** POST a phase change; a 409 saying the phase is not over yet is the server's storage catching up: retry. */
async function advance(path, notYet) {
  for (let attempt = 0; ; attempt++) {
    try {
      return (await api("POST", path)).data;
    } catch (err) {
      if (!(err instanceof ApiError && err.status === 409 && err.detail === notYet) || attempt > 30) throw err;
      await new Promise((r) => setTimeout(r, 1000));
    }
  }
}

// ---------- where the participant is ----------
async function resume() {
  state = (await api("GET", me())).data;
  const phase = state.phase;
  $("#progress").hidden = phase === "done";
  $("#progress").textContent = { practice: "Practice", training: "Training", testing: "Test", questionnaire: "Questions" }[phase] ?? "";
  if (phase === "practice") return store.get().read ? livePhase("practice") : show("instructions");
  if (phase === "training") return livePhase("training");
  if (phase === "testing" || !store.get().tested) return testPhase(); // watched before the questions and the end
  if (phase === "questionnaire") return show("questionnaire");
  return finish();
}

function livePhase(which) {
  const texts = study.texts[which];
  $("#live-heading").textContent = texts.heading;
  $("#live-intro").textContent = texts.paragraphs.join(" ");
  $("#live-next").hidden = true;
  show("live");
  return liveView.open(state[which], { objects: state.objects, onSpent: () => spent(which),
                                       showCredit: which === "training" && Boolean(study.credit_indicator) });
}

function spent(which) {
  liveView.say("The time is up.");
  setTimeout(() => guarded(async () => {
    liveView.close();
    if (which === "practice") {
      $("#live-next").textContent = "Start training";
      $("#live-next").hidden = false;
      $("#live-next").focus();
    } else {
      await advance(`${me()}/test`, "the training time is not used up yet");
      await resume();
    }
  }), SPENT_PAUSE_MS);
}

async function startTraining() {
  $("#live-next").hidden = true;
  await advance(`${me()}/training`, "the practice is not over yet");
  await resume();
}

async function testPhase() {
  $("#test-heading").textContent = study.texts.test.heading;
  $("#test-intro").textContent = study.texts.test.paragraphs.join(" ");
  $("#test-next").hidden = true;
  $("#test-score").hidden = true;
  show("test");
  playing?.abort();
  playing = new AbortController();
  const watched = store.get().watched ?? {};
  const results = Object.fromEntries(Object.entries(watched).map(([k, v]) => [Number(k), v]));
  const first = Object.keys(results).length;
  const score = await playback.play({
    participantId: store.get().participant_id, token: store.get().token, total: state.test.episodes,
    speed: state.test.playback_speed, first, results, signal: playing.signal,
    onWatched: (k, success) => store.save({ watched: { ...(store.get().watched ?? {}), [k]: success } }),
  });
  if (score === null) return;
  const wins = Object.values(results).filter(Boolean).length;
  $("#test-status").textContent = "The test is over.";
  $("#test-score").textContent = `Your robot did it in ${wins} of ${state.test.episodes} tests.`;
  $("#test-score").hidden = false;
  $("#test-next").hidden = false;
  $("#test-next").focus();
}

async function afterTest() {
  store.save({ tested: true });
  await resume(); // the questionnaire, or (without one) the end once the server has the score
}

async function submitQuestionnaire() {
  await api("POST", `${me()}/questionnaire`, { answers: questionnaireAnswers(study.texts.questionnaire) });
  await resume();
}

function finish() {
  const texts = { ...study.texts, debrief: state.debrief };
  fillTexts(texts);
  show("done");
  showCompletion(ctx, state.done, state.debrief.code_note);
}

// ---------- registration ----------
async function register() {
  if (!store.get().token) store.save({ token: newToken() });
  try {
    const path = studySlug ? `/api/studies/${studySlug}/participants` : "/api/robot-study/participants";
    const { data } = await call("POST", path, { body: registration(ctx), token: store.get().token });
    store.save({ participant_id: data.participant_id });
  } catch (err) {
    if (refused(err, ctx)) return;
    throw err;
  }
  return resume();
}


async function start() {
  if (await enterFromPlatform(ctx, store, register)) return;
  return store.get().participant_id ? resume() : show("consent");
}

function wire() {
  $("#consent").addEventListener("click", () => guarded(register));
  $("#instructions-next").addEventListener("click", () => guarded(() => { store.save({ read: true }); return resume(); }));
  $("#live-next").addEventListener("click", () => guarded(startTraining));
  $("#test-next").addEventListener("click", () => guarded(afterTest));
  $("#questionnaire").addEventListener("submit", (e) => { e.preventDefault(); guarded(submitQuestionnaire); });
  $("#error-reload").addEventListener("click", () => location.reload());
}

async function main() {
  study = (await call("GET", studySlug ? `/api/studies/${studySlug}` : "/api/robot-study")).data;
  ctx = platformFromUrl();
  store = storage(`coachlab:robot:${studySlug ? `s:${studySlug}:` : ""}${ctx.platform}:${ctx.worker_id ?? "direct"}`);
  $("#storage-warning").hidden = store.persistent;
  fillTexts(study.texts);
  $("#instructions-next").textContent = "Start the practice";
  if (study.texts.questionnaire) buildQuestionnaire(study.texts.questionnaire);
  liveView = new LiveView();
  playback = new TestPlayback();
  wire();
  if (notStarted(study)) return;
  await guarded(start);
}

main();
