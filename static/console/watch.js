// 5. Watching a live session while it runs, read-only: WS /ws/watch/{id}?token= brings the driver's frames
// (drawn on the live page's arena, camera and probability bars) and each press as it is given. The page
// never sends anything on this socket: watching does not drive and changes nothing that is stored.

import { ArenaView } from "../live/arena.js";
import { ProbBars, setText } from "../live/bars.js";
import { LiveSocket } from "../live/socket.js";
import { refused, token } from "./api.js";
import { $, clock, el } from "./dom.js";

const STATE = { connecting: "connecting…", connected: "watching", reconnecting: "connection lost, reconnecting…",
                refused: "refused", elsewhere: "reconnecting…", full: "reconnecting…" };
const sign = (v) => (v > 0 ? `+${v}` : `−${-v}`);
let arena = null, bars = null, socket = null, frame = null, raf = 0, presses = 0;

function setup() {
  const canvas = $("#watch-arena");
  canvas.style.pointerEvents = "none"; // nothing to drag: a watcher only looks
  arena = new ArenaView(canvas, { onPlace: () => {} });
  bars = new ProbBars($("#watch-probs"));
  const slot = $("#watch-slot");
  new ResizeObserver(() => {
    arena.resize(Math.max(100, Math.floor(Math.min(slot.clientWidth, slot.clientHeight || slot.clientWidth))));
    arena.draw();
  }).observe(slot);
}

function onMessage(message) {
  if (message.type === "frame") {
    frame = message;
    if (message.camera) $("#watch-camera").src = message.camera;
  } else if (message.type === "press") {
    presses += 1;
    setText($("#watch-count"), String(presses));
    const item = el("li", { data: { step: message.step, credited: message.credited_step ?? "", value: message.value },
                            className: message.value > 0 ? "good" : "bad" },
      el("strong", {}, sign(message.value)), ` at step ${message.step}`,
      message.credited_step === null || message.credited_step === undefined ? " (not credited)" : ` → decision ${message.credited_step}`);
    $("#watch-presses").prepend(item);
    while ($("#watch-presses").children.length > 200) $("#watch-presses").lastChild.remove();
  }
}

function loop() {
  if (frame) {
    arena.setFrame(frame);
    bars.show(frame.probs, frame.action);
    setText($("#watch-clock"), clock(frame.t));
    setText($("#watch-step"), `step ${frame.step}`);
    document.body.dataset.watchStep = String(frame.step);
    document.body.dataset.watchPaused = String(frame.paused);
  }
  arena.draw();
  raf = requestAnimationFrame(loop);
}

export async function show({ slug, id }) {
  $("#watch-replay").href = `#s/${slug}/replay/${id}`;
  if (!arena) setup();
  hide();
  frame = null;
  presses = 0;
  delete document.body.dataset.watchStep;
  setText($("#watch-count"), "0");
  $("#watch-presses").replaceChildren();
  $("#watch-title").textContent = `Watching live session ${id}`;
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const url = `${scheme}://${location.host}/ws/watch/${encodeURIComponent(id)}?token=${encodeURIComponent(token.get())}`;
  socket = new LiveSocket(url, {
    onMessage,
    onBinary: () => {},
    onStatus: (status) => {
      document.body.dataset.watch = status.state;
      let words = STATE[status.state] ?? status.state;
      if (status.code === 4401 || status.code === 4403 || status.code === 4404) {
        socket.stop();
        words = status.code === 4404 ? "the server knows no such live session" : "this token may not watch this session";
        document.body.dataset.watch = "refused";
        if (status.code === 4401) refused(status.reason || "the token was refused"); // revoked meanwhile: signed out
      }
      setText($("#watch-state"), words);
    },
  });
  socket.open();
  raf = requestAnimationFrame(loop);
}

export function hide() {
  socket?.stop();
  socket = null;
  cancelAnimationFrame(raf);
}
