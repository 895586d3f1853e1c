// The researcher's texts (from /api/study, i.e. the protocol file) onto the page, and the two forms
// built from them: the comprehension check and the questionnaire. Everything is set as text, never HTML.

const $ = (sel) => document.querySelector(sel);
const el = (tag, props = {}, ...children) => {
  const node = Object.assign(document.createElement(tag), props);
  node.append(...children);
  return node;
};
const CONSENT_FACTS = [["researcher", "Researcher"], ["institution", "Institution"], ["contact", "Contact"],
  ["ethics_approval", "Ethics approval"], ["payment", "Payment"], ["duration", "Duration"]];

export function fillTexts(texts) {
  document.title = `${texts.title} · CoachLab`;
  $("#title").textContent = texts.title;
  const c = texts.consent;
  $("#consent-summary").textContent = c.summary;
  $("#consent-facts").replaceChildren(...CONSENT_FACTS.flatMap(([k, label]) => [el("dt", { textContent: label }), el("dd", { textContent: c[k] })]));
  $("#consent-points").replaceChildren(...c.points.map((p) => el("li", { textContent: p })));
  $("#consent").textContent = c.agree;
  const ins = texts.instructions;
  $("#instructions-heading").textContent = ins.heading;
  $("#instructions-first").textContent = ins.paragraphs[0];
  $("#instructions-rest").replaceChildren(...ins.paragraphs.slice(1).map((p) => el("p", { textContent: p })));
  if (texts.comprehension) $("#instructions-retry").textContent = texts.comprehension.retry;
  const d = texts.debrief;
  $("#debrief-heading").textContent = d.heading;
  $("#debrief").replaceChildren(...d.paragraphs.map((p) => el("p", { textContent: p })));
  $("#debrief-contact").textContent = `Questions? ${c.researcher}, ${c.institution}. Contact: ${c.contact}`;
}

function choiceGroup(name, legend, choices, required) {
  return el("fieldset", { className: "question-set" }, el("legend", { textContent: legend }),
    ...choices.map((choice) => el("label", { className: "choice" },
      el("input", { type: "radio", name, value: choice, required }), el("span", { textContent: choice }))));
}

export function buildCheck(check) {
  $("#check-heading").textContent = check.heading;
  $("#check-items").replaceChildren(...check.questions.map((q) => choiceGroup(q.id, q.question, q.choices, true)));
}

export function checkAnswers(check) {
  const form = $("#check");
  return Object.fromEntries(check.questions.map((q) => [q.id, form.elements[q.id].value]));
}

function scaleGroup(item) {
  const points = [];
  for (let v = item.scale_min; v <= item.scale_max; v++) points.push(String(v));
  const group = choiceGroup(item.id, item.question, points, item.required);
  group.classList.add("scale");
  const ends = el("p", { className: "scale-ends" }, el("span", { textContent: item.min_label ?? "" }), el("span", { textContent: item.max_label ?? "" }));
  group.append(ends);
  return group;
}

export function buildQuestionnaire(q) {
  $("#questionnaire-heading").textContent = q.heading;
  $("#questionnaire-intro").textContent = q.intro;
  $("#questionnaire-items").replaceChildren(...q.items.map((item) => {
    if (item.kind === "choice") return choiceGroup(item.id, item.question, item.choices, item.required);
    if (item.kind === "scale") return scaleGroup(item);
    return el("label", { className: "question-set free" }, el("span", { className: "legend", textContent: item.question }),
      el("textarea", { name: item.id, rows: 3, maxLength: 2000, required: item.required }));
  }));
}

export function questionnaireAnswers(q) {
  const form = $("#questionnaire");
  const answers = {};
  for (const item of q.items) {
    const value = form.elements[item.id].value.trim();
    if (value === "") continue;
    answers[item.id] = item.kind === "scale" ? Number(value) : value;
  }
  return answers;
}
