// 2. A study's links: the participant link for Prolific (with the placeholders Prolific fills in), the URL of
// an MTurk external question, a direct link and a pilot link, each with a copy button; what each platform
// must be given back (a completion code per participant, or Prolific's completion link).

import { call } from "./api.js";
import { $, copyText, el } from "./dom.js";

const PROLIFIC = "PROLIFIC_PID={{%PROLIFIC_PID%}}&STUDY_ID={{%STUDY_ID%}}&SESSION_ID={{%SESSION_ID%}}";

export function linksOf(slug, origin = location.origin) {
  const base = `${origin}/s/${slug}/`;
  return [
    { key: "prolific", name: "Prolific", url: `${base}?${PROLIFIC}`,
      note: "Prolific's study URL: Prolific replaces the {{%…%}} placeholders with the participant's, study's and session's ids." },
    { key: "mturk", name: "MTurk external question", url: base,
      note: "The ExternalQuestion's ExternalURL: MTurk adds workerId, assignmentId, hitId and turkSubmitTo itself." },
    { key: "direct", name: "Direct", url: base, note: "Anyone else: a link to send or post." },
    { key: "pilot", name: "Pilot", url: `${base}?cohort=pilot`,
      note: "The same study; participants are marked pilot (reports leave them out by default)." },
  ];
}

export async function show({ slug }) {
  const study = await call("GET", `/api/admin/studies/${slug}`);
  $("#links-title").textContent = `Links · ${study.title}`;
  $("#links-status").textContent = study.status === "open" ? `${slug} is open: the links take participants now.`
    : `${slug} is ${study.status}: its links ${study.status === "draft" ? "say it has not started" : study.status === "paused" ? "take no new participants" : "are closed"} (open it on the studies page).`;
  $("#links").replaceChildren(...linksOf(slug).flatMap(({ key, name, url, note }) => {
    const status = el("span", { className: "muted copied", attrs: { role: "status" } });
    const field = el("input", { readOnly: true, value: url, className: "link", attrs: { "aria-label": `${name} link` }, data: { link: key } });
    const button = el("button", { type: "button", className: "small", data: { copy: key } }, "Copy");
    button.addEventListener("click", () => { field.select(); copyText(url, status); });
    return [el("dt", {}, name), el("dd", { data: { link: key } }, el("div", { className: "copy-row" }, field, button, status), el("p", { className: "muted" }, note))];
  }));
  $("#completion").replaceChildren(
    el("p", {}, "Every participant who finishes sees a completion code of their own (ten letters and digits, stored with them in the export)."),
    el("p", {}, el("strong", {}, "Prolific: "), "give Prolific's completion link to the server as ",
      el("code", {}, "COACHLAB_PROLIFIC_COMPLETION_URL=https://app.prolific.com/submissions/complete?cc=XXXXXXX"),
      "; Prolific participants are sent there with their code at the end. Choose “I'll redirect them using a URL” on Prolific."),
    el("p", {}, el("strong", {}, "MTurk: "), "nothing to give: the page submits the HIT to MTurk's externalSubmit with the participant's ",
      el("code", {}, "completion_code"), " (check it against the export before approving)."),
    el("p", {}, el("strong", {}, "Direct and pilot: "), "people paste the code where you asked them to."));
}
