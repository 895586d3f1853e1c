// The feedback slider: labelled ticks placed where the thumb's centre is at their value,
// taps on a tick give its value, keys move it, and the value reads as a number and its nearest label.
// The thumb's width is one CSS variable (--thumb) that both the thumb and the ticks use.

export class Slider {
  constructor(input, ticks, readout, { min, max, labels }) {
    Object.assign(this, { input, ticks, readout, min, max });
    // numeric order: Object.entries puts "0", "25", "50" before "-50", "-25"
    this.labels = Object.entries(labels).map(([k, text]) => [Number(k), text]).sort((a, b) => a[0] - b[0]);
    this.touched = false;
    input.min = String(min);
    input.max = String(max);
    ticks.replaceChildren(...this.labels.map(([v, text]) => this.tick(v, text)));
    input.addEventListener("input", () => { this.touched = true; this.show(); });
    input.addEventListener("keydown", (e) => this.key(e));
  }

  tick(v, text) {
    const li = document.createElement("li");
    li.dataset.value = String(v);
    li.style.left = `${((v - this.min) / (this.max - this.min)) * 100}%`;
    li.append(Object.assign(document.createElement("span"), { className: "tick-mark" }),
              Object.assign(document.createElement("span"), { className: "tick-value", textContent: signed(v) }),
              Object.assign(document.createElement("span"), { className: "tick-text", textContent: text }));
    li.addEventListener("click", () => { if (!this.input.disabled) { this.set(v); this.input.focus({ preventScroll: true }); } });
    return li;
  }

  get value() { return Math.round(Number(this.input.value) * 10) / 10; }

  set(v) {
    this.input.value = String(Math.max(this.min, Math.min(this.max, v)));
    this.touched = true;
    this.show();
  }

  /** Back to "do nothing", untouched, for a new trial. */
  reset() {
    this.input.value = "0";
    this.touched = false;
    this.show();
  }

  set enabled(on) {
    this.input.disabled = !on;
    this.ticks.classList.toggle("disabled", !on);
  }

  text(v) {
    const exact = this.labels.find(([k]) => k === v);
    if (exact) return `${signed(v)} · ${exact[1]}`;
    const near = this.labels.reduce((best, a) => (Math.abs(a[0] - v) < Math.abs(best[0] - v) ? a : best));
    return `${signed(v)} · near “${near[1]}”`;
  }

  show() {
    const text = this.text(this.value);
    this.readout.textContent = text;
    this.input.setAttribute("aria-valuetext", text);
  }

  key(e) {
    const steps = { ArrowLeft: -1, ArrowDown: -1, ArrowRight: 1, ArrowUp: 1, PageDown: -10, PageUp: 10 };
    if (e.key in steps) { e.preventDefault(); this.set(this.value + steps[e.key] * (e.shiftKey ? 5 : 1)); }
    else if (e.key === "Home") { e.preventDefault(); this.set(this.min); }
    else if (e.key === "End") { e.preventDefault(); this.set(this.max); }
  }
}

function signed(v) { return `${v > 0 ? "+" : ""}${v}`; }
