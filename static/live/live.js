// The live training page: one person trains Real-time COACH (or TAMER) on the simulated
// TurtleBot. It creates a live session (POST /api/live-sessions) or resumes the one saved
// in localStorage, drives it over WS /ws/live/{id}, draws each frame and sends the
// person's feedback, pauses, object moves and mode changes. The protocol: docs/live.md.

import { ApiError, call } from "../dog/api.js";
import { storage } from "../dog/storage.js";
import { ArenaView } from "./arena.js";
import { gamepadPoller, listenToKeys } from "./input.js";
import { Panel } from "./panel.js";
import { freeSpot } from "./scene.js";
import { LiveSocket } from "./socket.js";

const $ = (sel) => document.querySelector(sel);
const ALGORITHMS = { coach: "Real-time COACH", tamer: "TAMER" };
const PENDING_MS = 1000; // how long a sent pause or mode change outranks older frames

const store = storage("coachlab:live");
// What a press was credited to, shown for a moment after its ack (on unless ?credit=off)
const panel = new Panel({ showCredit: new URLSearchParams(location.search).get("credit") !== "off" });
const arena = new ArenaView($("#arena"), { onPlace: place });
let socket = null;
let frame = null;       // the latest frame from the server
let pending = {};       // {paused | mode: {value, until}}: what we asked for and have not yet seen
let drawn = null;       // the frame last shown in the panel, and whether the socket was open then
let drawnLive = false;
let unconfirmed = 0;    // feedback sent on this connection and not yet acknowledged
let dropped = 0;        // ...of which the connection dropped before an answer came

// ---------------------------------------------------------------- the session
function query() {
  const q = new URLSearchParams(location.search);
  const body = {};
  if (q.get("algorithm")) body.algorithm = q.get("algorithm");
  if (q.get("seed")) body.seed = Number(q.get("seed"));
  if (q.get("label")) body.label = q.get("label");
  body.reading = q.get("reading") ?? "live"; // the COACH people can teach (docs/robot.md); ?reading=paper for the paper's
  return { body, token: q.get("token") };
}

/** The stored session if the server still knows it, else a new one. */
const retrying = () => panel.showConnection("the server is not answering: retrying…", "reconnecting");

async function session() {
  const { body, token } = query();
  const saved = store.get();
  if (saved.session_id && (!body.algorithm || body.algorithm === saved.algorithm)
      && (saved.reading ?? "paper") === body.reading) {
    try {
      const { data } = await call("GET", `/api/live-sessions/${saved.session_id}`, { token: saved.token, onRetry: retrying });
      return { ...saved, ...data };
    } catch (err) {
      if (!(err instanceof ApiError) || ![401, 403, 404].includes(err.status)) throw err;
    }
  }
  const { data } = await call("POST", "/api/live-sessions", { body: { algorithm: "coach", ...body }, token, onRetry: retrying });
  store.save({ session_id: data.session_id, token: data.token, algorithm: body.algorithm ?? "coach", reading: body.reading });
  const { data: state } = await call("GET", `/api/live-sessions/${data.session_id}`, { token: data.token, onRetry: retrying });
  return { ...store.get(), ...state };
}

async function refreshCounts() {
  const { session_id, token } = store.get();
  try {
    const { data } = await call("GET", `/api/live-sessions/${session_id}`, { token });
    const arrived = panel.setCounts(data.feedback);
    if (dropped) {
      panel.say(`Of the ${dropped} unconfirmed press${dropped > 1 ? "es" : ""}, ${arrived} reached the server and count${arrived === 1 ? "s" : ""}.`);
      dropped = 0;
    }
  } catch {
    /* the counters stay as they were; the next reconnect tries again */
  }
}

function startOver() {
  socket?.stop();
  store.clear();
  location.reload();
}

// ---------------------------------------------------------------- the socket
function wsUrl(id, token) {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  return `${scheme}://${location.host}/ws/live/${encodeURIComponent(id)}?token=${encodeURIComponent(token)}`;
}

const CONNECTION_TEXT = {
  connecting: () => "connecting…",
  connected: () => "connected",
  reconnecting: (s) => `connection lost, reconnecting${s.attempt > 1 ? ` (attempt ${s.attempt})` : ""}…`,
  elsewhere: () => "driven from another window: waiting for it to let go…",
  full: () => "the server is running as many live sessions as it can: waiting for a free place…",
  refused: () => "refused",
};

function onStatus(status) {
  panel.showConnection(CONNECTION_TEXT[status.state](status), status.state);
  if (status.state === "connected") {
    panel.banner(null);
    if (status.reconnected) {
      panel.showReconnected(socket.connections - 1);
      refreshCounts(); // the server's counts settle any press whose ack was lost
    }
  } else if (status.state === "refused") {
    panel.banner(status.code === 4404 ? "The server no longer knows this session." : "This session is no longer valid (its token was refused).",
                 { label: "Start a new session", run: startOver });
  }
  if (status.state !== "connected" && unconfirmed) {
    // not resent: a late copy would reward another moment (docs/live.md); the counts tell after reconnecting
    dropped += unconfirmed;
    panel.say(`${dropped} press${dropped > 1 ? "es" : ""} not confirmed: the connection dropped before the server answered.`, true);
    unconfirmed = 0;
  }
}

function onMessage(message) {
  if (message.type === "frame") {
    frame = message;
    panel.showCamera(message.camera);
  } else if (message.type === "ack") {
    unconfirmed = Math.max(0, unconfirmed - 1);
    panel.acked(message);
  } else if (message.type === "error") {
    if (message.of === "feedback") unconfirmed = Math.max(0, unconfirmed - 1); // a press answered, by a no
    panel.refused(message.detail);
  }
}

/** Send a message; `expect` is what it changes, shown at once and kept until a frame agrees. */
function send(message, expect = {}) {
  if (!socket?.send(message)) {
    panel.say("Not connected: that was not sent.", true);
    return false;
  }
  const until = performance.now() + PENDING_MS;
  for (const [key, value] of Object.entries(expect)) pending[key] = { value, until };
  return true;
}

/** The frame as the person should see it: with the pause and mode they just asked for. */
function shown(f) {
  const now = performance.now();
  const view = { ...f };
  for (const [key, p] of Object.entries(pending)) {
    if (f[key] === p.value || now > p.until) delete pending[key];
    else view[key] = p.value;
  }
  return view;
}

// ---------------------------------------------------------------- commands
function feedback(value) {
  if (send({ type: "feedback", value })) unconfirmed += 1;
}

function place(what, x, y) {
  if (frame) send({ type: `place_${what}`, x: round(x), y: round(y) });
}

const round = (v) => Math.round(v * 1000) / 1000; // millimetres are plenty

function toggleObject(what) {
  if (!frame) return;
  if (frame[what]) {
    send({ type: `remove_${what}` });
    return;
  }
  const spot = freeSpot(frame, what, arena.side);
  if (spot) place(what, ...spot);
  else panel.say(`No free spot for the ${what}: move something first.`, true);
}

const COMMANDS = {
  "+1": () => feedback(1),
  "+4": () => feedback(4),
  "-1": () => feedback(-1),
  pause: () => {
    if (!frame) return;
    const paused = !shown(frame).paused;
    send({ type: paused ? "pause" : "resume" }, { paused });
  },
  mode: () => {
    if (!frame) return;
    const mode = shown(frame).mode === "test" ? "train" : "test";
    send({ type: "mode", mode }, { mode });
  },
  reset: () => send({ type: "reset_robot" }),
};

function wireControls() {
  listenToKeys((name) => COMMANDS[name]());
  document.querySelectorAll("[data-feedback]").forEach((b) =>
    b.addEventListener("click", () => feedback(Number(b.dataset.feedback))));
  $("#pause").addEventListener("click", COMMANDS.pause);
  $("#mode").addEventListener("click", COMMANDS.mode);
  $("#reset").addEventListener("click", COMMANDS.reset);
  $("#ball").addEventListener("click", () => toggleObject("ball"));
  $("#cylinder").addEventListener("click", () => toggleObject("cylinder"));
  $("#new-session").addEventListener("click", startOver);
  const slot = $(".arena-slot");
  new ResizeObserver(() => {
    arena.resize(Math.max(100, Math.floor(Math.min(slot.clientWidth, slot.clientHeight))));
  }).observe(slot);
}

// ---------------------------------------------------------------- the loop
const pollGamepads = gamepadPoller((name) => COMMANDS[name]());
let pads = 0;

function loop() {
  const connected = pollGamepads();
  if (connected !== pads) {
    pads = connected;
    $("#gamepad-state").textContent = connected ? " · gamepad connected" : "";
  }
  if (frame) {
    const expecting = Object.keys(pending).length > 0; // before shown() lets expired wishes go
    const view = { ...shown(frame), live: socket?.connected ?? false };
    arena.setFrame(view);
    if (frame !== drawn || expecting || view.live !== drawnLive) {
      panel.showFrame(view);
      panel.showObjects(view);
      drawn = frame;
      drawnLive = view.live;
    }
  }
  arena.draw();
  requestAnimationFrame(loop);
}

async function main() {
  wireControls();
  requestAnimationFrame(loop);
  let state;
  try {
    state = await session();
  } catch (err) {
    const text = err instanceof ApiError && [401, 403].includes(err.status)
      ? `This server does not let the page start a live session by itself (${err.message}). Open the page with ?token=… (the admin token or a robot-study participant's token).`
      : `Could not start a live session: ${err.message}`;
    panel.banner(text, { label: "Try again", run: () => location.reload() });
    panel.showConnection("not connected", "refused");
    return;
  }
  $("#algorithm").textContent = `· ${ALGORITHMS[state.algorithm] ?? state.algorithm}`;
  document.body.dataset.session = state.session_id;
  if (state.arena) arena.side = state.arena;
  panel.setCounts(state.feedback);
  socket = new LiveSocket(wsUrl(state.session_id, state.token), {
    onMessage, onStatus,
  });
  socket.open();
}

main();
