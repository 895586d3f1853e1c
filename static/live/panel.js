// Everything beside the arena: the camera image, the action probabilities, the feedback
// counters and acknowledgements, the session clock and the state line.

import { ProbBars, setText } from "./bars.js";

const $ = (sel) => document.querySelector(sel);
const FEEDBACK_NAMES = { 1: "+1: good", 4: "+4: very good", "-1": "−1: bad" };
const sign = (v) => (v > 0 ? `+${v}` : `−${-v}`);
// the server's refusals (docs/live.md) in the person's words; others are shown as they come
const REFUSALS = {
  "session is paused": "Paused: feedback counts only while the robot runs.",
  "learning is off in test mode": "Testing: learning is off, so feedback is not taken (t trains again).",
  "outside the arena": "That does not fit inside the walls.",
  "inside another body": "Something is in the way there.",
  "time is up": "Time is up: this session's training time is spent.",
};

const text = (sel, value) => setText(typeof sel === "string" ? $(sel) : sel, value);

const CREDIT_MS = 2500; // how long "credited: ..." stays up after a press's ack

export class Panel {
  /** `showCredit`: after each ack, say what the learner credited the press to (the server's `credited`). */
  constructor({ showCredit = false } = {}) {
    this.showCredit = showCredit;
    this.creditTimer = null;
    this.counts = { 1: 0, 4: 0, "-1": 0 };
    this.bars = new ProbBars($("#probs"));
    this.ackTimer = null;
  }

  /** The latest frame's numbers: clock, step, probabilities, the state words. */
  showFrame(frame) {
    const t = frame.t;
    const minutes = Math.floor(t / 60);
    text("#clock", `${minutes}:${(t - minutes * 60).toFixed(1).padStart(4, "0")}`);
    text("#step", `step ${frame.step}`);
    this.bars.show(frame.probs, frame.action);
    this.showRun(frame);
  }

  /** Running or paused, training or testing; `live`: connected (a session nobody drives does not tick). */
  showRun({ paused, mode, live = true }) {
    document.body.dataset.paused = String(paused);
    document.body.dataset.mode = mode;
    text("#run-state", !live ? "stopped" : paused ? "paused" : "running");
    text("#mode-state", mode === "test" ? "Testing (learning off)" : "Training");
    text("#pause", paused ? "Continue" : "Pause");
    $("#pause").setAttribute("aria-pressed", String(paused));
    text("#mode", mode === "test" ? "Train" : "Test");
    $("#mode").setAttribute("aria-pressed", String(mode === "test"));
    const off = !live || paused || mode === "test"; // the server refuses feedback then, and says why
    document.querySelectorAll("[data-feedback]").forEach((b) => b.setAttribute("aria-disabled", String(off)));
    const overlay = $("#overlay");
    const words = [!live && "Reconnecting…", live && paused && "Paused", mode === "test" && "Testing: learning off"];
    overlay.hidden = !words.some(Boolean);
    text(overlay, words.filter(Boolean).join(" · "));
  }

  showObjects(frame) {
    text("#ball", frame.ball ? "Remove ball" : "Add ball");
    text("#cylinder", frame.cylinder ? "Remove cylinder" : "Add cylinder");
  }

  showConnection(words, state) {
    document.body.dataset.connection = state;
    text("#connection-state", words);
  }

  /** Say, until the next blip, that the page reconnected by itself. */
  showReconnected(times) {
    const note = $("#reconnected");
    note.hidden = false;
    note.textContent = `reconnected by itself at ${new Date().toLocaleTimeString()}${times > 1 ? ` (${times}×)` : ""}`;
    document.body.dataset.reconnects = String(times);
  }

  /** A frame's camera image (a PNG data URL, on some frames only; the last one stays up). */
  showCamera(url) {
    if (url) $("#camera").src = url;
  }

  /** The server's counts; returns how many more presses they hold than the page had counted. */
  setCounts(counts) {
    const before = this.total();
    for (const value of [1, 4, -1]) this.counts[value] = counts[value > 0 ? `+${value}` : `${value}`] ?? 0;
    this.renderCounts();
    return this.total() - before;
  }

  total() {
    return this.counts[1] + this.counts[4] + this.counts["-1"];
  }

  renderCounts() {
    document.querySelectorAll("[data-feedback]").forEach((button) => {
      const value = button.dataset.feedback;
      text(button.querySelector(".count"), String(this.counts[value]));
      button.setAttribute("aria-label", `${FEEDBACK_NAMES[value]}, ${this.counts[value]} given`);
    });
  }

  acked({ value, step, credited }) {
    this.counts[value] += 1;
    this.renderCounts();
    this.say(`${sign(value)} acknowledged at step ${step}`);
    if (this.showCredit && credited) this.credited(credited);
    const button = document.querySelector(`[data-feedback="${value}"]`);
    button.classList.add("acked");
    setTimeout(() => button.classList.remove("acked"), 250);
  }

  /** "credited: turning left, 0.2 s before your press", for a moment. */
  credited({ action, seconds }) {
    const el = $("#credited");
    el.textContent = `credited: ${action}, ${seconds.toFixed(1)} s before your press`;
    el.hidden = false;
    clearTimeout(this.creditTimer);
    this.creditTimer = setTimeout(() => { el.hidden = true; }, CREDIT_MS);
  }

  say(words, refused = false) {
    const ack = $("#ack");
    ack.textContent = words;
    ack.classList.toggle("refused", refused);
  }

  /** The server refused a message: say why. */
  refused(detail) {
    this.say(REFUSALS[detail] ?? `Refused: ${detail}`, true);
  }

  banner(words, action) {
    $("#banner").hidden = !words;
    $("#banner-text").textContent = words || "";
    const button = $("#banner-action");
    button.hidden = !action;
    if (action) {
      button.textContent = action.label;
      button.onclick = action.run;
    }
  }
}
