// Building the console's DOM from data. Everything a participant, a protocol or a researcher wrote
// becomes text (textContent), never HTML: `el` takes strings as text nodes only.

/** An element: `el("td", {className: "n"}, "text", otherNode)`; attributes via `attrs`, data via `data`. */
export function el(tag, props = {}, ...children) {
  const node = document.createElement(tag);
  const { attrs = {}, data = {}, on = {}, ...rest } = props ?? {};
  Object.assign(node, rest);
  for (const [k, v] of Object.entries(attrs)) if (v !== undefined && v !== null) node.setAttribute(k, v);
  for (const [k, v] of Object.entries(data)) node.dataset[k] = v;
  for (const [k, v] of Object.entries(on)) node.addEventListener(k, v);
  node.append(...children.flat().filter((c) => c !== null && c !== undefined && c !== false).map((c) => (c instanceof Node ? c : String(c))));
  return node;
}

export const $ = (sel, root = document) => root.querySelector(sel);

/** A table from column names and rows of cells (strings, numbers or nodes). */
export function fillTable(table, columns, rows, { rowData } = {}) {
  const head = el("thead", {}, el("tr", {}, columns.map((c) => el("th", { attrs: { scope: "col" } }, c))));
  const body = el("tbody", {}, rows.map((cells, i) => el("tr", { data: rowData ? rowData(i) : {} },
    cells.map((c) => el("td", { className: typeof c === "number" ? "n" : "" }, c)))));
  table.replaceChildren(head, body);
}

export function seconds(s) {
  if (s === null || s === undefined || Number.isNaN(s)) return "–";
  const m = Math.floor(s / 60);
  return m ? `${m} min ${String(Math.round(s - m * 60)).padStart(2, "0")} s` : `${Math.round(s)} s`;
}

export function clock(t) {
  const minutes = Math.floor(t / 60);
  return `${minutes}:${(t - minutes * 60).toFixed(1).padStart(4, "0")}`;
}

/** An ISO time as "2026-03-01 14:05:09 UTC" (the server's times are UTC). */
export function when(iso) {
  if (!iso) return "–";
  const d = new Date(iso.endsWith("Z") || /[+-]\d\d:\d\d$/.test(iso) ? iso : `${iso}Z`);
  return Number.isNaN(d.getTime()) ? String(iso) : `${d.toISOString().slice(0, 19).replace("T", " ")} UTC`;
}

export function ago(iso) {
  if (!iso) return "–";
  const s = (Date.now() - Date.parse(iso.endsWith("Z") || /[+-]\d\d:\d\d$/.test(iso) ? iso : `${iso}Z`)) / 1000;
  return s < 60 ? `${Math.max(0, Math.round(s))} s ago` : s < 3600 ? `${Math.round(s / 60)} min ago` : `${(s / 3600).toFixed(1)} h ago`;
}

/** Copy `value` to the clipboard; says what happened in `status`. */
export async function copyText(value, status) {
  try {
    await navigator.clipboard.writeText(value);
    status.textContent = "copied";
  } catch {
    status.textContent = "select the link and copy it (the browser refused the clipboard)";
  }
  setTimeout(() => { status.textContent = ""; }, 4000);
}
