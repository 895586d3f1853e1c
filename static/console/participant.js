// 4. A participant, from the study's export files: the dog study's slider values by trial, check and
// questionnaire; the robot study's training curve, test and score, and links to their live sessions.

import { call, csv } from "./api.js";
import { lineChart } from "./chart.js";
import { $, el, fillTable, when } from "./dom.js";

const PHASE_COLOURS = { practice: "#9aa3b2", training: "#2f5fd0" };
const mine = (rows, id) => rows.filter((r) => r.participant_id === id);
const base = (slug) => `/api/admin/studies/${slug}/export`;

function facts(pairs) {
  $("#participant-facts").replaceChildren(...pairs.map(([k, v]) => el("div", {}, el("dt", {}, k), // a pair stays together
    el("dd", { data: { fact: k } }, v === "" || v === null || v === undefined ? "–" : String(v)))));
}

function forms(checkRows, questionnaireRows, withCheck) {
  $("#participant-check-title").hidden = !withCheck;
  $("#participant-check").hidden = !withCheck;
  if (withCheck) fillTable($("#participant-check"), ["attempt", "item", "answer", "right"],
    checkRows.map((r) => [Number(r.attempt), r.item, r.answer, r.correct === "True" || r.correct === "true" || r.correct === "1" ? "yes" : "no"]));
  fillTable($("#participant-questionnaire"), ["item", "answer"], questionnaireRows.map((r) => [r.item, r.answer]));
}

async function dog(slug, id) {
  const [people, responses, check, questionnaire] = await Promise.all(
    ["participants", "responses", "comprehension", "questionnaire"].map((f) => csv(`${base(slug)}/${f}.csv`)));
  const [who] = mine(people, id);
  if (!who) throw new Error("no participant of this study has this id");
  facts([["condition", who.condition], ["cohort", who.cohort], ["platform", who.platform], ["status", who.status],
         ["started", when(who.started_at)], ["completed", when(who.completed_at)], ["answers", who.n_responses],
         ["check attempts", who.comprehension_attempts], ["completion code", who.completion_code]]);
  const answers = mine(responses, id).map((r) => ({ ...r, trial: Number(r.trial_index), value: Number(r.value) }));
  const phases = [...new Set(answers.map((r) => r.phase))];
  lineChart($("#participant-chart"), phases.map((phase) => ({
    name: phase, colour: PHASE_COLOURS[phase] ?? "#444",
    points: answers.filter((r) => r.phase === phase).map((r) => [r.trial, r.value]),
  })), { x: { label: "trial", min: 0 }, y: { label: "slider value", min: -50, max: 50 } });
  $("#participant-chart-caption").textContent = `Slider values by trial (${answers.length} answers; ${phases.join(", ")}). −50 is the worst, 50 the best.`;
  $("#participant-sessions").replaceChildren();
  forms(mine(check, id), mine(questionnaire, id), true);
}

function sessionLink(slug, label, sessionId) {
  if (!sessionId) return null;
  return el("li", {}, `${label} `, el("code", {}, sessionId.slice(0, 8)), " · ",
    el("a", { href: `#s/${slug}/watch/${sessionId}`, data: { watch: sessionId } }, "watch"), " · ",
    el("a", { href: `#s/${slug}/replay/${sessionId}`, data: { replay: sessionId } }, "replay"));
}

async function robot(slug, id) {
  const [people, curves, questionnaire] = await Promise.all(
    ["robot_participants", "robot_curves", "robot_questionnaire"].map((f) => csv(`${base(slug)}/${f}.csv`)));
  const [who] = mine(people, id);
  if (!who) throw new Error("no participant of this study has this id");
  facts([["algorithm", who.algorithm], ["behaviour", who.behavior], ["cohort", who.cohort], ["platform", who.platform],
         ["status", who.status], ["phase", who.phase], ["started", when(who.started_at)], ["completed", when(who.completed_at)],
         ["test episodes", who.test_episodes ? `${who.test_successes} of ${who.test_episodes} succeeded` : ""],
         ["score", who.score], ["presses (+1 / +4 / −1)", `${who.feedback_plus1} / ${who.feedback_plus4} / ${who.feedback_minus1}`],
         ["completion code", who.completion_code]]);
  const curve = mine(curves, id).map((r) => [Number(r.t), Number(r.success)]);
  lineChart($("#participant-chart"), [{ name: "curve", colour: "#2f5fd0", points: curve }],
            { x: { label: "training time (s)", min: 0 }, y: { label: "success rate", min: 0, max: 1 } });
  $("#participant-chart-caption").textContent = `Training curve: how often the robot as trained by then does the task (${curve.length} points). ` +
    (who.score !== "" ? `Final score ${who.score}.` : "No score yet.");
  const list = [sessionLink(slug, "training session", who.training_session_id), sessionLink(slug, "practice session", who.practice_session_id)].filter(Boolean);
  $("#participant-sessions").replaceChildren(el("h3", {}, "Live sessions"),
    list.length ? el("ul", { className: "sessions" }, list) : el("p", { className: "muted" }, "None yet."));
  forms([], mine(questionnaire, id), false);
}

export async function show({ slug, id }) {
  $("#participant-title").textContent = `Participant ${id}`;
  const { kind } = await call("GET", `/api/admin/studies/${slug}`);
  await (kind === "dog" ? dog(slug, id) : robot(slug, id));
}
