// The dog's grid: cells of one size, the dog, its trail, the judged move's arrow, one-move animations.
// y counts upwards (the protocol's coordinates), so row 0 is drawn at the bottom. The dog is
// placed by the same row and column arithmetic as the CSS grid's equal tracks, so it always
// sits exactly on the cell that `data-at` names.

const DOG_SVG = `
<svg viewBox="0 0 64 64" aria-hidden="true">
  <ellipse cx="32" cy="40" rx="18" ry="13" fill="#a0622d"/>
  <circle cx="32" cy="24" r="13" fill="#b8743a"/>
  <ellipse cx="19" cy="22" rx="5" ry="10" fill="#6b3e1a" transform="rotate(-20 19 22)"/>
  <ellipse cx="45" cy="22" rx="5" ry="10" fill="#6b3e1a" transform="rotate(20 45 22)"/>
  <circle cx="27" cy="22" r="2.3" fill="#1b1b1b"/>
  <circle cx="37" cy="22" r="2.3" fill="#1b1b1b"/>
  <ellipse cx="32" cy="29" rx="3.5" ry="2.6" fill="#1b1b1b"/>
</svg>`;

const SVG_NS = "http://www.w3.org/2000/svg";
const REDUCED = window.matchMedia("(prefers-reduced-motion: reduce)").matches;
export const MOVE_MS = REDUCED ? 150 : 650;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function svg(tag, attrs) {
  const el = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
  return el;
}

export class Grid {
  constructor(container, layout, label) {
    this.layout = layout;
    this.root = document.createElement("div");
    this.root.className = "grid";
    this.root.setAttribute("role", "img");
    this.root.setAttribute("aria-label", label);
    this.root.style.setProperty("--cols", layout.width);
    this.root.style.setProperty("--rows", layout.height);
    const green = new Set(layout.green.map(([x, y]) => `${x},${y}`));
    for (let y = layout.height - 1; y >= 0; y--) {
      for (let x = 0; x < layout.width; x++) {
        const cell = document.createElement("div");
        cell.className = "cell";
        if (green.has(`${x},${y}`)) cell.classList.add("green");
        if (x === layout.goal[0] && y === layout.goal[1]) cell.classList.add("goal");
        if (x === layout.start[0] && y === layout.start[1]) cell.classList.add("start");
        cell.dataset.cell = `${x},${y}`;
        this.root.append(cell);
      }
    }
    this.arrow = this.makeArrow();
    this.dog = document.createElement("div");
    this.dog.className = "dog";
    this.dog.innerHTML = DOG_SVG;
    this.root.append(this.arrow, this.dog);
    container.replaceChildren(this.root);
    this.place(layout.start, { instant: true });
  }

  makeArrow() {
    const { width, height } = this.layout;
    const box = svg("svg", { class: "move-arrow", viewBox: `0 0 ${width} ${height}`, "aria-hidden": "true" });
    const id = `head-${Math.random().toString(36).slice(2)}`;
    const marker = svg("marker", { id, viewBox: "0 0 10 10", refX: "5", refY: "5", markerWidth: "3", markerHeight: "3", orient: "auto" });
    marker.append(svg("path", { d: "M0,0 L10,5 L0,10 z", class: "arrow-head" }));
    const defs = svg("defs", {});
    defs.append(marker);
    this.fromRing = svg("rect", { class: "arrow-from", width: "0.8", height: "0.8", rx: "0.12" });
    this.halo = svg("line", { class: "arrow-halo" });
    this.line = svg("line", { class: "arrow-line", "marker-end": `url(#${id})` });
    box.append(defs, this.fromRing, this.halo, this.line);
    box.setAttribute("hidden", "");  // an SVG element has no .hidden property
    return box;
  }

  /** A contrasting arrow from the old cell's centre into the new cell, kept until `hideArrow`. */
  showArrow([fx, fy], [tx, ty]) {
    const row = (y) => this.layout.height - 1 - y;
    const [x1, y1, x2, y2] = [fx + 0.5, row(fy) + 0.5, tx + 0.5, row(ty) + 0.5];
    const ends = { x1: x1 + (x2 - x1) * 0.1, y1: y1 + (y2 - y1) * 0.1, x2: x1 + (x2 - x1) * 0.72, y2: y1 + (y2 - y1) * 0.72 };
    for (const l of [this.halo, this.line]) for (const [k, v] of Object.entries(ends)) l.setAttribute(k, v);
    this.fromRing.setAttribute("x", fx + 0.1);
    this.fromRing.setAttribute("y", row(fy) + 0.1);
    this.arrow.removeAttribute("hidden");
  }

  hideArrow() { this.arrow.setAttribute("hidden", ""); }

  place([x, y], { instant = false } = {}) {
    if (instant) this.dog.style.transition = "none";
    this.dog.style.left = `calc(${x} * 100% / var(--cols))`;
    this.dog.style.top = `calc(${this.layout.height - 1 - y} * 100% / var(--rows))`;
    this.dog.dataset.at = `${x},${y}`;
    if (instant) {
      void this.dog.offsetWidth; // apply the jump before re-enabling transitions
      this.dog.style.transition = "";
    }
  }

  clearTrail() {
    this.root.querySelectorAll(".visited").forEach((c) => c.classList.remove("visited"));
  }

  markVisited([x, y]) {
    this.root.querySelector(`[data-cell="${x},${y}"]`)?.classList.add("visited");
  }

  /** Show the dog at `from`, walk it to `to`, then leave the arrow; resolves when the move has been seen. */
  async move(from, to) {
    this.hideArrow();
    this.place(from, { instant: true });
    this.markVisited(from);
    this.root.dataset.moving = "";
    await new Promise((r) => requestAnimationFrame(r));
    const arrived = this.transitionEnd();
    this.place(to);
    await Promise.all([sleep(MOVE_MS), arrived]); // a slow device: the move counts as seen once the dog is there
    this.markVisited(to);
    delete this.root.dataset.moving;
    this.showArrow(from, to);
  }

  /** Resolves when the dog's slide ends (or, if no transition runs, a little after it would have). */
  transitionEnd() {
    return new Promise((resolve) => {
      const done = () => { clearTimeout(timer); this.dog.removeEventListener("transitionend", onEnd); resolve(); };
      const onEnd = (e) => { if (e.target === this.dog) done(); };
      const timer = setTimeout(done, MOVE_MS + 1500);
      this.dog.addEventListener("transitionend", onEnd);
    });
  }

  /** Walk a whole path (the example behaviours); `signal` stops it between moves. */
  async walk(path, signal) {
    this.clearTrail();
    this.hideArrow();
    this.place(path[0], { instant: true });
    for (let i = 1; i < path.length && !signal?.aborted; i++) await this.move(path[i - 1], path[i]);
  }
}
