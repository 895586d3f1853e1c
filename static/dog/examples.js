// The example dogs: they walk one after the other (so each can be watched), each with its own replay.

import { Grid } from "./grid.js";

export class Examples {
  constructor(box, study) {
    this.paths = study.examples;
    this.run = null;
    box.replaceChildren(...study.example_order.map((name) => this.figure(name, study.layout)));
    this.figures = [...box.querySelectorAll(".example")];
  }

  figure(name, layout) {
    const figure = Object.assign(document.createElement("figure"), { className: "example" });
    figure.dataset.example = name;
    const caption = document.createElement("figcaption");
    caption.append(/^[aeiou]/i.test(name) ? "An " : "A ", Object.assign(document.createElement("strong"), { textContent: name }), " dog");
    const slot = Object.assign(document.createElement("div"), { className: "grid-slot" });
    const replay = Object.assign(document.createElement("button"), { className: "secondary small replay", type: "button", textContent: "Replay" });
    replay.addEventListener("click", () => this.play(figure));
    figure.append(caption, slot, replay);
    figure.grid = new Grid(slot, layout, `An example of a ${name} dog walking to the goal`);
    return figure;
  }

  /** Walk every example in turn, or only `only`; a new call (or `stop`) ends the one before. */
  async play(only = null) {
    this.stop();
    const run = new AbortController();
    this.run = run;
    for (const figure of this.figures) {
      if (only && figure !== only) continue;
      if (run.signal.aborted) return;
      figure.dataset.playing = "";
      await figure.grid.walk(this.paths[figure.dataset.example], run.signal);
      delete figure.dataset.playing;
    }
  }

  stop() {
    this.run?.abort();
    this.figures?.forEach((f) => delete f.dataset.playing);
  }
}
