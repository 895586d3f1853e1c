// The robot's test, replayed as it is computed: the server tests the trained robot on fresh placements
// with learning off, one episode at a time (GET .../test), and the page replays each episode's poses on
// the live page's arena view, `speed` times faster than simulated time, while the next one is computed.

import { call } from "../dog/api.js";
import { ArenaView } from "../live/arena.js";

const $ = (sel) => document.querySelector(sel);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const POLL_MS = 1000;

/** A frame of the live protocol from a stored pose [t, x, y, heading, ball x, y, cylinder x, y]. */
function frameOf(pose, step) {
  const [t, x, y, heading, bx, by, cx, cy] = pose;
  return { step, t, robot: { x, y, heading }, ball: bx === null ? null : { x: bx, y: by },
           cylinder: cx === null ? null : { x: cx, y: cy } };
}

export class TestPlayback {
  constructor() {
    const canvas = $("#test-arena");
    canvas.style.pointerEvents = "none"; // nothing to drag: the robot is on its own
    this.arena = new ArenaView(canvas, { onPlace: () => {} });
    const slot = document.querySelector("#screen-test .arena-slot");
    new ResizeObserver(() => {
      this.arena.resize(Math.max(100, Math.floor(Math.min(slot.clientWidth, slot.clientHeight))));
      this.arena.draw();
    }).observe(slot);
  }

  dots(total, results) {
    $("#test-dots").replaceChildren(...Array.from({ length: total }, (_, k) => {
      const li = document.createElement("li");
      const r = results[k];
      li.dataset.result = r === undefined ? "pending" : r ? "success" : "fail";
      li.textContent = String(k + 1);
      li.setAttribute("aria-label", `Test ${k + 1}: ${r === undefined ? "to come" : r ? "did it" : "did not do it"}`);
      return li;
    }));
  }

  /** Replay episodes from `first` on; `results` ({k: success}) holds those already watched. Resolves with the score. */
  async play({ participantId, token, total, speed, first, results, onWatched, signal }) {
    this.dots(total, results);
    for (let k = first; k < total; k++) {
      let episode;
      while (!episode) {
        if (signal.aborted) return null;
        const { data } = await call("GET", `/api/robot-study/participants/${participantId}/test?first=${k}`, { token });
        episode = data.episodes.find((e) => e.k === k);
        if (!episode) {
          $("#test-status").textContent = k === 0 ? "Getting the test ready…" : `Setting up test ${k + 1}…`;
          await sleep(POLL_MS);
        }
      }
      $("#test-status").textContent = `Test ${k + 1} of ${total}: watch the robot`;
      document.body.dataset.testEpisode = String(k);
      await this.animate(episode.frames, speed, signal);
      if (signal.aborted) return null;
      results[k] = episode.success;
      this.dots(total, results);
      $("#test-status").textContent = `Test ${k + 1} of ${total}: ${episode.success ? "the robot did it" : "the robot did not do it"}`;
      onWatched(k, episode.success);
      await sleep(800);
    }
    return Object.values(results).filter(Boolean).length / total;
  }

  animate(frames, speed, signal) {
    return new Promise((resolve) => {
      const start = performance.now();
      const step = () => {
        if (signal.aborted) return resolve();
        const t = ((performance.now() - start) / 1000) * speed;
        let i = 0;
        while (i + 1 < frames.length && frames[i + 1][0] <= t) i++;
        this.arena.setFrame(frameOf(frames[i], i));
        this.arena.draw();
        if (i + 1 >= frames.length) return resolve();
        requestAnimationFrame(step);
      };
      this.arena.trail = [];
      requestAnimationFrame(step);
    });
  }
}
