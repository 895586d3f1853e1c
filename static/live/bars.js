// The action probabilities as bars, one per action in the environment's order: the live page's
// "What the robot would do", and the console's watch and replay views (read-only copies of it).

import { ACTIONS, ACTION_LABELS } from "./scene.js";

/** Set an element's text only when it changes (a live region would otherwise repeat itself). */
export function setText(el, value) {
  if (el.textContent !== value) el.textContent = value;
}

export class ProbBars {
  /** Bars in the list `list` (an <ol>); `label` words each meter's accessible name. */
  constructor(list, { label = (name) => `Probability of ${name}` } = {}) {
    this.bars = ACTIONS.map((action, i) => {
      const li = document.createElement("li");
      li.dataset.action = action;
      const name = document.createElement("span");
      name.className = "name";
      name.textContent = ACTION_LABELS[i];
      const track = document.createElement("span");
      track.className = "track";
      track.setAttribute("role", "meter");
      track.setAttribute("aria-valuemin", "0");
      track.setAttribute("aria-valuemax", "100");
      track.setAttribute("aria-label", label(ACTION_LABELS[i].toLowerCase()));
      const fill = document.createElement("span");
      fill.className = "fill";
      track.append(fill);
      const value = document.createElement("span");
      value.className = "value";
      li.append(name, track, value);
      list.append(li);
      return { li, fill, value, track };
    });
  }

  /** `probs` in ACTIONS' order; `chosen` the action's name (highlighted), or null. */
  show(probs, chosen = null) {
    probs.forEach((p, i) => {
      const bar = this.bars[i];
      const percent = Math.round(p * 100);
      bar.fill.style.width = `${(p * 100).toFixed(1)}%`;
      setText(bar.value, `${percent}%`);
      bar.track.setAttribute("aria-valuenow", String(percent));
      bar.li.classList.toggle("chosen", ACTIONS[i] === chosen);
    });
  }
}
