// Where the participant came from (MTurk, Prolific or a direct link), what each platform's link
// must carry, and every message a participant may see about it, each telling them what to do.

import { ApiError, TOOK_PART, call, studySlug } from "./api.js";
import { blocked, show } from "./screens.js";

const $ = (sel) => document.querySelector(sel);
const MTURK_HOSTS = ["https://www.mturk.com", "https://workersandbox.mturk.com"];
const PLATFORM_NAME = { mturk: "Mechanical Turk", prolific: "Prolific" };

/** A placeholder the platform did not fill in (e.g. Prolific's {{%PROLIFIC_PID%}}) counts as missing. */
const given = (v) => (v && !/^\{\{.*\}\}$/.test(v) ? v : null);

export function platformFromUrl(search = location.search) {
  const q = new URLSearchParams(search);
  const cohort = q.get("cohort");
  if (q.has("assignmentId") || q.has("workerId") || q.has("hitId") || q.has("turkSubmitTo")) {
    const preview = q.get("assignmentId") === "ASSIGNMENT_ID_NOT_AVAILABLE";
    return {
      platform: "mturk", worker_id: given(q.get("workerId")), assignment_id: preview ? null : given(q.get("assignmentId")),
      hit_id: given(q.get("hitId")), turkSubmitTo: q.get("turkSubmitTo"), preview, cohort,
      required: ["worker_id", "assignment_id", "hit_id"],
    };
  }
  if (q.has("PROLIFIC_PID") || q.has("STUDY_ID") || q.has("SESSION_ID")) {
    return { platform: "prolific", worker_id: given(q.get("PROLIFIC_PID")), study_id: given(q.get("STUDY_ID")),
             session_id: given(q.get("SESSION_ID")), preview: false, cohort, required: ["worker_id", "study_id", "session_id"] };
  }
  return { platform: "direct", worker_id: null, preview: false, cohort, required: [] };
}

export const missingIds = (ctx) => !ctx.preview && ctx.required.some((k) => !ctx[k]);

/** The registration body: the platform, its ids and the cohort of a pilot link. */
export function registration(ctx) {
  const body = { platform: ctx.platform };
  for (const k of ["worker_id", "assignment_id", "hit_id", "study_id", "session_id", "cohort"]) if (ctx[k]) body[k] = ctx[k];
  return body;
}

export function notFromPlatform(ctx) {
  const name = PLATFORM_NAME[ctx.platform];
  return [`Please open this study from ${name}`,
    `This link is missing the details ${name} adds to it, so your participation could not be recorded or paid. ` +
    `Go back to ${name} and open the study from there.`];
}

export function alreadyTookPart(ctx) {
  const advice = {
    mturk: "You took part in this study on another HIT, and each person can take part only once. " +
           "Please return this HIT on Mechanical Turk: it cannot be paid a second time.",
    prolific: "You took part in this study in another session, and each person can take part only once. " +
              "Please return this submission on Prolific: it cannot be paid a second time.",
    direct: "Each person can take part in this study once. Thank you for your interest!",
  }[ctx.platform];
  return ["You have already taken part", advice];
}

export function mturkSubmitUrl(ctx) {
  const target = (ctx.turkSubmitTo || "").replace(/\/$/, "");
  return MTURK_HOSTS.includes(target) ? `${target}/mturk/externalSubmit` : null;
}

/** What to do with a completion code that no platform takes automatically. */
export function codeAdvice(ctx, done, codeNote) {
  if (ctx.platform === "mturk") {
    return "Copy this code, go back to this HIT's page on Mechanical Turk, paste it into the completion code box there and submit the HIT.";
  }
  if (ctx.platform === "prolific" && !done.redirect_url) return "Copy this code and enter it on Prolific to complete your submission.";
  return codeNote;
}

/** A sentence for any failure: what happened in plain words and what to do now. */
export function explain(err, { contact, saved }) {
  const kept = saved ? " Your answers so far are saved." : "";
  if (err instanceof ApiError && err.status === 401) return "This session is no longer valid. Reload the page to start again.";
  if (err instanceof ApiError && err.status === 409) return `This page is out of date (it may be open in another tab). Reload the page to continue where you left off.${kept}`;
  if (err instanceof ApiError && err.status === 422) return `This study link is not valid. Please open the study again from where you found it; if that does not help, contact the researcher. Contact: ${contact}`;
  return `Something went wrong on our side. Reload the page to try again; if it happens again, contact the researcher.${kept} Contact: ${contact}`;
}

/** The completion code on the done screen (#completion-code), and its way to the platform: MTurk's form
 *  (only ever for the assignment that completed), Prolific's link, or advice on what to do with it. */
export function showCompletion(ctx, done, codeNote) {
  $("#completion-code").textContent = done.completion_code;
  const action = ctx.platform === "mturk" ? mturkSubmitUrl(ctx) : null;
  if (action && done.assignment_id === ctx.assignment_id) {  // only ever the assignment that completed
    const form = $("#mturk-form");
    form.action = action;
    form.assignmentId.value = done.assignment_id;
    form.completion_code.value = done.completion_code;
    form.hidden = false;
    setTimeout(() => form.requestSubmit(), 3000);
  } else if (done.redirect_url) {
    $("#prolific-link").href = done.redirect_url;
    $("#prolific-note").hidden = false;
    setTimeout(() => location.assign(done.redirect_url), 3000);
  } else {
    $("#code-note").textContent = codeAdvice(ctx, done, codeNote);
    $("#code-note").hidden = false;
  }
}

/** Before consent: "new", "resume" (the token's own participant), or null once a worker who took part already
 *  (say, on another assignment, or in the other study) has been told so. */
export async function eligible(ctx, token) {
  const path = studySlug ? `/api/studies/${studySlug}/eligibility`
    : location.pathname.startsWith("/robot-study/") ? "/api/studies/robot/eligibility" : "/api/participants/eligibility";
  try {
    const { data } = await call("POST", path, { body: registration(ctx), token });
    return data.status;
  } catch (err) {
    if (refused(err, ctx)) return null;
    throw err;
  }
}

/** A study's page before it opens (GET /api/studies/{slug} says draft): says so, and true. */
export function notStarted(study) {
  if (study.status !== "draft") return false;
  blocked(["This study has not started", `${study.notice[0].toUpperCase()}${study.notice.slice(1)}: come back later.`]);
  return true;
}

/** A 409 at registration or before consent, told to the participant: they took part already, or the study
 *  has not started, is paused or is closed (the server's sentence). False for any other error. */
export function refused(err, ctx) {
  if (!(err instanceof ApiError && err.status === 409)) return false;
  if (err.detail === TOOK_PART) blocked(alreadyTookPart(ctx));
  else blocked(["This study is not taking part now", `${err.detail[0].toUpperCase()}${err.detail.slice(1)}.`]);
  return true;
}

/** The crowd hand-off both studies' pages start with: an MTurk preview shows the task and registers
 *  nobody; a platform link without its ids is stopped; a platform worker is checked before consent
 *  (resumed with `register` when their stored token is theirs). Returns true once it has taken the
 *  page somewhere; false for a direct link, which the page resumes itself. */
export async function enterFromPlatform(ctx, store, register) {
  if (ctx.preview) {
    $("#preview-banner").hidden = false;
    $("#instructions-next").disabled = true;
    $("#instructions-next").textContent = "Accept the HIT to start";
    show("instructions");
    return true;
  }
  if (missingIds(ctx)) { blocked(notFromPlatform(ctx)); return true; }
  if (ctx.platform === "direct") return false;
  const status = await eligible(ctx, store.get().token);
  if (status === "resume") await register(); // confirms the token (200) and resumes
  else if (status !== null) { store.clear(); show("consent"); } // a token this server does not know: start afresh
  return true;
}
