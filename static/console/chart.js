// A small SVG line and dot chart, sized to its box: series of (x, y) points with axes and ticks.
// Built with createElementNS; labels are text nodes.

const NS = "http://www.w3.org/2000/svg";

function svg(tag, attrs = {}, text) {
  const node = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== undefined) node.textContent = text;
  return node;
}

function ticks(lo, hi, n = 5) {
  const span = hi - lo || 1;
  const step = 10 ** Math.floor(Math.log10(span / n));
  const nice = [1, 2, 5, 10].map((m) => m * step).find((s) => span / s <= n) ?? step * 10;
  const out = [];
  for (let v = Math.ceil(lo / nice) * nice; v <= hi + 1e-9; v += nice) out.push(Math.round(v * 1e6) / 1e6);
  return out;
}

/** Draw `series` ([{name, colour, points: [[x, y]], line, dots}]) into the <svg> `target`.
 *  `x`, `y`: {label, min?, max?}. Returns the mapping (toPx) for tests and marks. */
export function lineChart(target, series, { x, y, width = 640, height = 260 }) {
  const pad = { left: 48, right: 12, top: 12, bottom: 36 };
  const all = series.flatMap((s) => s.points);
  const xs = all.map((p) => p[0]), ys = all.map((p) => p[1]);
  const x0 = x.min ?? Math.min(0, ...xs), x1 = x.max ?? Math.max(1, ...xs);
  const y0 = y.min ?? Math.min(...ys, 0), y1 = y.max ?? Math.max(...ys, 1);
  const px = (v) => pad.left + ((v - x0) / (x1 - x0 || 1)) * (width - pad.left - pad.right);
  const py = (v) => height - pad.bottom - ((v - y0) / (y1 - y0 || 1)) * (height - pad.top - pad.bottom);
  target.setAttribute("viewBox", `0 0 ${width} ${height}`);
  target.replaceChildren();
  const axes = svg("g", { class: "axes" });
  for (const v of ticks(y0, y1)) {
    axes.append(svg("line", { x1: pad.left, x2: width - pad.right, y1: py(v), y2: py(v), class: v === 0 ? "zero" : "grid" }));
    axes.append(svg("text", { x: pad.left - 6, y: py(v) + 4, "text-anchor": "end" }, String(v)));
  }
  for (const v of ticks(x0, x1, 8)) axes.append(svg("text", { x: px(v), y: height - pad.bottom + 16, "text-anchor": "middle" }, String(v)));
  axes.append(svg("text", { x: (pad.left + width - pad.right) / 2, y: height - 4, "text-anchor": "middle", class: "label" }, x.label));
  axes.append(svg("text", { x: 12, y: (pad.top + height - pad.bottom) / 2, "text-anchor": "middle", class: "label",
                            transform: `rotate(-90 12 ${(pad.top + height - pad.bottom) / 2})` }, y.label));
  target.append(axes);
  for (const s of series) {
    const g = svg("g", { class: "series", "data-series": s.name });
    if (s.line !== false && s.points.length > 1) {
      g.append(svg("polyline", { points: s.points.map(([a, b]) => `${px(a)},${py(b)}`).join(" "), fill: "none", stroke: s.colour, "stroke-width": 2 }));
    }
    if (s.dots !== false) {
      for (const [a, b] of s.points) g.append(svg("circle", { cx: px(a), cy: py(b), r: 3.5, fill: s.colour, "data-x": a, "data-y": b }));
    }
    target.append(g);
  }
  return { px, py };
}
