// Everything beside the arena: the camera image, the action probabilities, the feedback
// counters and acknowledgements, the session clock and the state line.

import { ACTIONS, ACTION_LABELS } from "./scene.js";

const $ = (sel) => document.querySelector(sel);
const FEEDBACK_NAMES = { 1: "+1: good", 4: "+4: very good", "-1": "−1: bad" };
const sign = (v) => (v > 0 ? `+${v}` : `−${-v}`);

export class Panel {
  constructor() {
    this.counts = { 1: 0, 4: 0, "-1": 0 };
    this.bars = ACTIONS.map((action, i) => {
      const li = document.createElement("li");
      li.dataset.action = action;
      li.innerHTML = `<span class="name"></span><span class="track" role="meter" aria-valuemin="0" aria-valuemax="100"><span class="fill"></span></span><span class="value"></span>`;
      li.querySelector(".name").textContent = ACTION_LABELS[i];
      li.querySelector(".track").setAttribute("aria-label", `Probability of ${ACTION_LABELS[i].toLowerCase()}`);
      $("#probs").append(li);
      return { li, fill: li.querySelector(".fill"), value: li.querySelector(".value"), track: li.querySelector(".track") };
    });
    this.ackTimer = null;
  }

  /** The latest frame's numbers: clock, step, probabilities, the state words. */
  showFrame(frame) {
    const t = frame.t;
    const minutes = Math.floor(t / 60);
    $("#clock").textContent = `${minutes}:${(t - minutes * 60).toFixed(1).padStart(4, "0")}`;
    $("#step").textContent = `step ${frame.step}`;
    frame.probs.forEach((p, i) => {
      const bar = this.bars[i];
      const percent = Math.round(p * 100);
      bar.fill.style.width = `${(p * 100).toFixed(1)}%`;
      bar.value.textContent = `${percent}%`;
      bar.track.setAttribute("aria-valuenow", String(percent));
      bar.li.classList.toggle("chosen", ACTIONS[i] === frame.action);
    });
    this.showRun(frame);
  }

  showRun({ paused, mode }) {
    document.body.dataset.paused = String(paused);
    document.body.dataset.mode = mode;
    $("#run-state").textContent = paused ? "paused" : "running";
    $("#mode-state").textContent = mode === "test" ? "Testing (learning off)" : "Training";
    $("#pause").textContent = paused ? "Continue" : "Pause";
    $("#pause").setAttribute("aria-pressed", String(paused));
    $("#mode").textContent = mode === "test" ? "Train" : "Test";
    $("#mode").setAttribute("aria-pressed", String(mode === "test"));
    const off = paused || mode === "test"; // the server refuses feedback then, and says why
    document.querySelectorAll("[data-feedback]").forEach((b) => b.setAttribute("aria-disabled", String(off)));
    const overlay = $("#overlay");
    overlay.hidden = !paused && mode !== "test";
    overlay.textContent = [paused && "Paused", mode === "test" && "Testing: learning off"].filter(Boolean).join(" · ");
  }

  showObjects(frame) {
    $("#ball").textContent = frame.ball ? "Remove ball" : "Add ball";
    $("#cylinder").textContent = frame.cylinder ? "Remove cylinder" : "Add cylinder";
  }

  showConnection(text, state) {
    document.body.dataset.connection = state;
    $("#connection-state").textContent = text;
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

  setCounts(counts) {
    for (const value of [1, 4, -1]) this.counts[value] = counts[value > 0 ? `+${value}` : `${value}`] ?? 0;
    this.renderCounts();
  }

  renderCounts() {
    document.querySelectorAll("[data-feedback]").forEach((button) => {
      const value = button.dataset.feedback;
      button.querySelector(".count").textContent = String(this.counts[value]);
      button.setAttribute("aria-label", `${FEEDBACK_NAMES[value]}, ${this.counts[value]} given`);
    });
  }

  acked({ value, step }) {
    this.counts[value] += 1;
    this.renderCounts();
    this.say(`${sign(value)} acknowledged at step ${step}`);
    const button = document.querySelector(`[data-feedback="${value}"]`);
    button.classList.add("acked");
    setTimeout(() => button.classList.remove("acked"), 250);
  }

  say(text, refused = false) {
    const ack = $("#ack");
    ack.textContent = text;
    ack.classList.toggle("refused", refused);
  }

  banner(text, action) {
    $("#banner").hidden = !text;
    $("#banner-text").textContent = text || "";
    const button = $("#banner-action");
    button.hidden = !action;
    if (action) {
      button.textContent = action.label;
      button.onclick = action.run;
    }
  }
}
