// The dog's grid: cells, the dog, its trail, and one-move animations.
// y counts upwards (the protocol's coordinates), so row 0 is drawn at the bottom.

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

const REDUCED = window.matchMedia("(prefers-reduced-motion: reduce)").matches;
export const MOVE_MS = REDUCED ? 150 : 650;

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
    this.dog = document.createElement("div");
    this.dog.className = "dog";
    this.dog.innerHTML = DOG_SVG;
    this.root.append(this.dog);
    container.replaceChildren(this.root);
    this.place(layout.start, { instant: true });
  }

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

  /** Show the dog at `from`, then walk it to `to`; resolves when the move has been seen. */
  move(from, to) {
    this.place(from, { instant: true });
    this.markVisited(from);
    return new Promise((resolve) => {
      requestAnimationFrame(() => {
        this.place(to);
        setTimeout(() => { this.markVisited(to); resolve(); }, MOVE_MS);
      });
    });
  }

  /** Walk a whole path (the example behaviours). */
  async walk(path) {
    this.clearTrail();
    this.place(path[0], { instant: true });
    for (let i = 1; i < path.length; i++) await this.move(path[i - 1], path[i]);
  }
}
