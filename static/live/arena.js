// The arena from above, drawn from the latest frame's poses, and dragging the ball and the
// cylinder with a mouse, a pen or a finger (pointer events). Objects are always drawn where
// the server last said they are; a drag shows a dashed outline at the pointer and moves the
// object there as it goes (so the ball can lure the robot), and once more where it is dropped.
// A replay sets `path` (the robot's whole route, metres) and `marks` (points on it, each with a
// colour: where presses were given and credited), drawn under the objects.

import { COLOURS, HFOV, RADIUS, geometry } from "./scene.js";

const TRAIL_SECONDS = 6;
const CARRIED = 0.25; // m from one frame to the next: more than the robot drives in a second, so it was carried
const MOVE_EVERY_MS = 150;   // while dragging, at most this often a place message
const GRAB = { mouse: 0.08, pen: 0.08, touch: 0.22 }; // how far outside an object a press still grabs it, m

export class ArenaView {
  constructor(canvas, { onPlace }) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.onPlace = onPlace;
    this.side = undefined;
    this.frame = null;
    this.trail = [];
    this.path = null;   // [{x, y}]: the whole route, drawn in full (a replay)
    this.marks = [];    // [{x, y, colour, ring}]: points on it
    this.drag = null;
    this.size = 0;
    canvas.addEventListener("pointerdown", (e) => this.down(e));
    canvas.addEventListener("pointermove", (e) => this.move(e));
    canvas.addEventListener("pointerup", (e) => this.up(e, true));
    canvas.addEventListener("pointercancel", (e) => this.up(e, false));
  }

  /** Fit the canvas to a square `size` CSS pixels wide, sharp on high-density screens. */
  resize(size) {
    const dpr = window.devicePixelRatio || 1;
    this.size = size;
    this.canvas.style.width = this.canvas.style.height = `${size}px`;
    this.canvas.width = this.canvas.height = Math.round(size * dpr);
    this.ctx.setTransform(this.canvas.width / size, 0, 0, this.canvas.height / size, 0, 0);
  }

  setFrame(frame) {
    if (this.frame && frame.step < this.frame.step) this.trail = []; // another session
    this.frame = frame;
    const last = this.trail[this.trail.length - 1];
    if (last && Math.hypot(last.x - frame.robot.x, last.y - frame.robot.y) > CARRIED) this.trail = [];
    if (!last || last.x !== frame.robot.x || last.y !== frame.robot.y) this.trail.push({ ...frame.robot, t: frame.t });
    while (this.trail.length && this.trail[0].t < frame.t - TRAIL_SECONDS) this.trail.shift();
  }

  geo() {
    return geometry(this.size, this.side);
  }

  draw() {
    const { ctx, size, frame } = this;
    if (!size) return;
    const g = this.geo();
    ctx.fillStyle = COLOURS.floor;
    ctx.fillRect(0, 0, size, size);
    ctx.strokeStyle = "rgba(0, 0, 0, 0.07)"; // a metre grid, for a sense of scale
    ctx.lineWidth = 1;
    ctx.beginPath();
    for (let m = 1; m < g.side; m++) {
      ctx.moveTo(m * g.scale, 0);
      ctx.lineTo(m * g.scale, size);
      ctx.moveTo(0, m * g.scale);
      ctx.lineTo(size, m * g.scale);
    }
    ctx.stroke();
    ctx.strokeStyle = COLOURS.wall;
    ctx.lineWidth = Math.max(3, size / 120);
    ctx.strokeRect(ctx.lineWidth / 2, ctx.lineWidth / 2, size - ctx.lineWidth, size - ctx.lineWidth);
    if (!frame) return;
    const { x, y, heading } = frame.robot;
    const [rx, ry] = g.toPx(x, y);
    ctx.fillStyle = COLOURS.view; // the camera's field of view, 3 m deep (screen y points down)
    ctx.beginPath();
    ctx.moveTo(rx, ry);
    ctx.arc(rx, ry, 3 * g.scale, -heading - HFOV / 2, -heading + HFOV / 2);
    ctx.closePath();
    ctx.fill();
    if (this.trail.length > 1) {
      ctx.strokeStyle = "rgba(30, 60, 160, 0.35)";
      ctx.lineWidth = 2;
      ctx.beginPath();
      this.trail.forEach((p, i) => ctx[i ? "lineTo" : "moveTo"](...g.toPx(p.x, p.y)));
      ctx.stroke();
    }
    if (this.path?.length > 1) {
      ctx.strokeStyle = "rgba(30, 60, 160, 0.22)";
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      this.path.forEach((p, i) => { // a break where the robot was carried (put back at the start), as the trail
        const q = this.path[i - 1];
        ctx[q && Math.hypot(q.x - p.x, q.y - p.y) <= CARRIED ? "lineTo" : "moveTo"](...g.toPx(p.x, p.y));
      });
      ctx.stroke();
    }
    for (const m of this.marks) {
      const [px, py] = g.toPx(m.x, m.y);
      ctx.beginPath();
      ctx.arc(px, py, m.ring ? 6 : 3.5, 0, 2 * Math.PI);
      if (m.ring) {
        ctx.strokeStyle = m.colour;
        ctx.lineWidth = 2;
        ctx.stroke();
      } else {
        ctx.fillStyle = m.colour;
        ctx.fill();
      }
    }
    if (frame.cylinder) disc(ctx, g, frame.cylinder, RADIUS.cylinder, COLOURS.cylinder);
    if (frame.ball) disc(ctx, g, frame.ball, RADIUS.ball, COLOURS.ball);
    disc(ctx, g, frame.robot, RADIUS.robot, COLOURS.robot);
    ctx.strokeStyle = COLOURS.heading;
    ctx.lineWidth = Math.max(2, g.scale * 0.03);
    ctx.beginPath();
    ctx.moveTo(rx, ry);
    ctx.lineTo(...g.toPx(x + RADIUS.robot * 0.9 * Math.cos(heading), y + RADIUS.robot * 0.9 * Math.sin(heading)));
    ctx.stroke();
    if (this.drag) {
      const [px, py] = g.toPx(this.drag.x, this.drag.y);
      ctx.setLineDash([6, 4]);
      ctx.strokeStyle = COLOURS[this.drag.what];
      ctx.lineWidth = 2;
      ctx.beginPath();
      ctx.arc(px, py, RADIUS[this.drag.what] * g.scale, 0, 2 * Math.PI);
      ctx.stroke();
      ctx.setLineDash([]);
    }
  }

  metres(e) {
    const box = this.canvas.getBoundingClientRect();
    return this.geo().toMetres(e.clientX - box.left, e.clientY - box.top);
  }

  /** The object under a press, if any (the nearer one when both are close). */
  hit(x, y, pointerType) {
    const slack = GRAB[pointerType] ?? GRAB.mouse;
    const near = ["ball", "cylinder"]
      .filter((what) => this.frame?.[what])
      .map((what) => ({ what, d: Math.hypot(this.frame[what].x - x, this.frame[what].y - y) - RADIUS[what] }))
      .filter(({ d }) => d <= slack)
      .sort((a, b) => a.d - b.d);
    return near[0]?.what ?? null;
  }

  /** Whether the object may go to (x, y) as far as the page can tell (the server has the last word). */
  clear(what, x, y) {
    const r = RADIUS[what];
    if (!this.geo().inside(x, y, r)) return false;
    return ["robot", "ball", "cylinder"].filter((o) => o !== what && this.frame?.[o])
      .every((o) => Math.hypot(this.frame[o].x - x, this.frame[o].y - y) > RADIUS[o] + r + 0.02);
  }

  down(e) {
    const [x, y] = this.metres(e);
    const what = this.hit(x, y, e.pointerType);
    if (!what || this.drag) return;
    e.preventDefault();
    this.canvas.setPointerCapture(e.pointerId);
    this.drag = { what, x, y, pointerId: e.pointerId, sentAt: 0 };
    this.canvas.dataset.dragging = what;
  }

  move(e) {
    if (!this.drag) {
      if (e.pointerType === "mouse") this.canvas.style.cursor = this.hit(...this.metres(e), "mouse") ? "grab" : "";
      return;
    }
    if (e.pointerId !== this.drag.pointerId) return;
    [this.drag.x, this.drag.y] = this.metres(e);
    const now = performance.now();
    if (now - this.drag.sentAt >= MOVE_EVERY_MS && this.clear(this.drag.what, this.drag.x, this.drag.y)) {
      this.drag.sentAt = now;
      this.onPlace(this.drag.what, this.drag.x, this.drag.y, { final: false });
    }
  }

  up(e, dropped) {
    if (!this.drag || e.pointerId !== this.drag.pointerId) return;
    const { what, x, y } = this.drag;
    this.drag = null;
    delete this.canvas.dataset.dragging;
    if (dropped) this.onPlace(what, ...this.metres(e), { final: true });
    else this.onPlace(what, x, y, { final: true });
  }
}

function disc(ctx, g, pose, r, colour) {
  ctx.fillStyle = colour;
  ctx.beginPath();
  ctx.arc(...g.toPx(pose.x, pose.y), r * g.scale, 0, 2 * Math.PI);
  ctx.fill();
}
