// The practice and the training: one live session at a time on the study page, with the live page's
// own parts (the arena drawn from frames and dragging, the self-reconnecting socket, keys and gamepad;
// docs/live.md). What is the study's: the time left of the session's budget (its limit_step; the clock
// runs only while the robot runs), no test mode and no action probabilities (the algorithm stays blind),
// only the objects the study's behaviour uses, and `onSpent` once the budget is used up.

import { call } from "../dog/api.js";
import { ArenaView } from "../live/arena.js";
import { gamepadPoller, listenToKeys } from "../live/input.js";
import { DT, freeSpot } from "../live/scene.js";
import { LiveSocket } from "../live/socket.js";

const $ = (sel) => document.querySelector(sel);
const sign = (v) => (v > 0 ? `+${v}` : `−${-v}`);
const NAMES = { 1: "+1: good", 4: "+4: very good", "-1": "−1: bad" };
const REFUSALS = {
  "session is paused": "Paused: press space (or Continue) first; feedback counts only while the robot moves.",
  "time is up": "The time is up.",
  "outside the arena": "That does not fit inside the walls.",
  "inside another body": "Something is in the way there.",
};

const clock = (seconds) => {
  const s = Math.max(0, Math.ceil(seconds));
  return `${Math.floor(s / 60)}:${String(s % 60).padStart(2, "0")}`;
};

export class LiveView {
  constructor() {
    this.arena = new ArenaView($("#arena"), { onPlace: (what, x, y) => this.place(what, x, y) });
    this.socket = null;
    this.frame = null;
    this.live = null;
    this.counts = { 1: 0, 4: 0, "-1": 0 };
    const commands = { "+1": () => this.feedback(1), "+4": () => this.feedback(4), "-1": () => this.feedback(-1),
                       pause: () => this.togglePause(), reset: () => this.send({ type: "reset_robot" }), mode: () => {} };
    listenToKeys((name) => { if (this.live) commands[name](); });
    this.pollPads = gamepadPoller((name) => { if (this.live) commands[name](); });
    document.querySelectorAll("[data-feedback]").forEach((b) =>
      b.addEventListener("click", () => this.feedback(Number(b.dataset.feedback))));
    $("#pause").addEventListener("click", () => this.togglePause());
    $("#reset").addEventListener("click", () => this.send({ type: "reset_robot" }));
    $("#ball").addEventListener("click", () => this.toggle("ball"));
    $("#cylinder").addEventListener("click", () => this.toggle("cylinder"));
    const slot = document.querySelector("#screen-live .arena-slot");
    new ResizeObserver(() => this.arena.resize(Math.max(100, Math.floor(Math.min(slot.clientWidth, slot.clientHeight)))))
      .observe(slot);
    requestAnimationFrame(() => this.loop());
  }

  /** Drive `live` ({session_id, token, limit_step}) until its budget is spent; `objects`: what may be moved. */
  async open(live, { objects, onSpent, showCredit = false }) {
    this.close();
    this.showCredit = showCredit;
    this.live = live;
    this.onSpent = onSpent;
    this.spent = false;
    this.frame = null;
    delete document.body.dataset.step;
    document.body.dataset.session = live.session_id;
    $("#cylinder").hidden = !objects.includes("cylinder");
    const { data } = await call("GET", `/api/live-sessions/${live.session_id}`, { token: live.token });
    this.setCounts(data.feedback);
    const scheme = location.protocol === "https:" ? "wss" : "ws";
    const url = `${scheme}://${location.host}/ws/live/${encodeURIComponent(live.session_id)}?token=${encodeURIComponent(live.token)}`;
    this.socket = new LiveSocket(url, { onMessage: (m) => this.message(m), onStatus: (s) => this.status(s) });
    this.socket.open();
  }

  close() {
    this.socket?.stop();
    this.socket = null;
    this.live = null;
  }

  send(message) {
    if (!this.socket?.send(message)) this.say("Not connected: that was not sent.", true);
  }

  feedback(value) {
    if (this.frame && !this.spent) this.send({ type: "feedback", value });
  }

  togglePause() {
    if (this.frame && !this.spent) this.send({ type: this.frame.paused ? "resume" : "pause" });
  }

  place(what, x, y) {
    if (this.frame) this.send({ type: `place_${what}`, x: Math.round(x * 1000) / 1000, y: Math.round(y * 1000) / 1000 });
  }

  toggle(what) {
    if (!this.frame) return;
    if (this.frame[what]) return this.send({ type: `remove_${what}` });
    const spot = freeSpot(this.frame, what, this.arena.side);
    if (spot) this.place(what, ...spot);
    else this.say(`No free spot for the ${what}: move something first.`, true);
  }

  message(m) {
    if (m.type === "frame") {
      this.frame = m;
      if (m.camera) $("#camera").src = m.camera;
      this.arena.setFrame(m);
      this.show(m);
    } else if (m.type === "ack") {
      this.counts[m.value] += 1;
      this.renderCounts();
      this.say(`${sign(m.value)} received`);
      if (this.showCredit && m.credited) this.credited(m.credited);
      const button = document.querySelector(`[data-feedback="${m.value}"]`);
      button.classList.add("acked");
      setTimeout(() => button.classList.remove("acked"), 250);
    } else if (m.type === "error") {
      this.say(REFUSALS[m.detail] ?? `Refused: ${m.detail}`, true);
    }
  }

  /** The protocol's credit indicator: "credited: turning left, 0.2 s before your press", for a moment. */
  credited({ action, seconds }) {
    const el = $("#credited");
    el.textContent = `credited: ${action}, ${seconds.toFixed(1)} s before your press`;
    el.hidden = false;
    clearTimeout(this.creditTimer);
    this.creditTimer = setTimeout(() => { el.hidden = true; }, 2500);
  }

  status(s) {
    const words = { connected: "", connecting: "connecting…", reconnecting: "connection lost, reconnecting…",
                    elsewhere: "open in another window: waiting for it to let go…",
                    full: "the server is busy: waiting for a free place…", refused: "this session is no longer valid" };
    $("#connection-state").textContent = words[s.state] ? ` · ${words[s.state]}` : "";
    document.body.dataset.connection = s.state;
  }

  show(f) {
    const total = this.live.limit_step * DT;
    const left = total - f.t;
    $("#time-left").textContent = clock(left);
    $("#budget-fill").style.width = `${Math.min(100, (f.t / total) * 100).toFixed(1)}%`;
    const spent = f.step >= this.live.limit_step;
    $("#run-state").textContent = spent ? "time is up" : f.paused ? "paused: the clock has stopped" : "";
    $("#pause").textContent = f.paused ? "Continue" : "Pause";
    $("#pause").setAttribute("aria-pressed", String(f.paused));
    $("#ball").textContent = f.ball ? "Remove ball" : "Add ball";
    $("#cylinder").textContent = f.cylinder ? "Remove cylinder" : "Add cylinder";
    document.querySelectorAll("[data-feedback], #pause, #reset").forEach((b) => b.setAttribute("aria-disabled", String(spent)));
    const overlay = $("#overlay");
    overlay.hidden = !f.paused;
    overlay.textContent = spent ? "Time is up" : "Paused";
    document.body.dataset.paused = String(f.paused);
    document.body.dataset.step = String(f.step);
    if (spent && !this.spent) {
      this.spent = true;
      this.onSpent?.();
    }
  }

  setCounts(feedback) {
    for (const v of [1, 4, -1]) this.counts[v] = feedback[v > 0 ? `+${v}` : `${v}`] ?? 0;
    this.renderCounts();
  }

  renderCounts() {
    document.querySelectorAll("[data-feedback]").forEach((b) => {
      const v = b.dataset.feedback;
      b.querySelector(".count").textContent = String(this.counts[v]);
      b.setAttribute("aria-label", `${NAMES[v]}, ${this.counts[v]} given`);
    });
  }

  say(words, refused = false) {
    $("#ack").textContent = words;
    $("#ack").classList.toggle("refused", refused);
  }

  loop() {
    this.pollPads();
    this.arena.draw();
    requestAnimationFrame(() => this.loop());
  }
}
