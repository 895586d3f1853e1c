// 7. Data: the study's export as one ZIP (the files of `coachlab export --study SLUG`, study.json and the
// audit log), and the report of `coachlab report` in the page, with its cohort filter and the models.
// The report is the server's own HTML, parsed (scripts never run) and shown without its style sheet.

import { blob, call, text } from "./api.js";
import { $ } from "./dom.js";

let slug = null;
let wired = false;

async function download() {
  $("#download-state").textContent = "preparing…";
  try {
    const file = await blob(`/api/admin/studies/${slug}/export.zip`);
    const url = URL.createObjectURL(file);
    const a = document.createElement("a");
    a.href = url;
    a.download = `${slug}-export.zip`; // the name the server gives it
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10_000);
    $("#download-state").textContent = `downloaded ${slug}-export.zip (${Math.round(file.size / 1024)} KB)`;
  } catch (err) {
    $("#download-state").textContent = `refused: ${err.message}`;
  }
}

/** The report's body as nodes of this page: its tables, headings, findings and figures; never a script. */
function reportNodes(html) {
  // The report's own <style> is cut out before parsing: a parsed document keeps this page's policy,
  // which refuses inline style (and reports it), and the page's style sheet styles the report instead.
  const doc = new DOMParser().parseFromString(html.replace(/<style[\s\S]*?<\/style\s*>/gi, ""), "text/html");
  doc.querySelectorAll("script, style, link, meta, iframe, object, embed").forEach((n) => n.remove());
  doc.querySelectorAll("*").forEach((n) => {
    for (const attr of [...n.attributes]) {
      const value = attr.value.trim().toLowerCase();
      if (/^on/i.test(attr.name) || attr.name === "style" || (/^(href|src|action|formaction|xlink:href)$/i.test(attr.name)
          && !value.startsWith("#") && !value.startsWith("data:image/"))) n.removeAttribute(attr.name);
    }
  });
  doc.querySelectorAll("img").forEach((img) => { if (!img.getAttribute("src")?.startsWith("data:image/")) img.remove(); });
  return [...doc.body.childNodes].map((n) => document.adoptNode(n));
}

async function report(e) {
  e?.preventDefault();
  const form = $("#report-form");
  const query = new URLSearchParams({ cohort: form.cohort.value, models: form.models.checked ? "true" : "false" });
  $("#report-state").textContent = "computing the report…";
  $("#report").hidden = true;
  document.body.dataset.report = "loading";
  try {
    const html = await text(`/api/admin/studies/${slug}/report.html?${query}`);
    $("#report").replaceChildren(...reportNodes(html));
    $("#report").hidden = false;
    $("#report-state").textContent = "";
    document.body.dataset.report = "shown";
  } catch (err) {
    $("#report-state").textContent = err.message;
    document.body.dataset.report = "refused";
  }
}

export async function show(where) {
  slug = where.slug;
  const study = await call("GET", `/api/admin/studies/${slug}`); // refused here for another study's collaborator
  $("#data-title").textContent = `Data · ${study.title}`;
  $("#report").hidden = true;
  $("#report").replaceChildren();
  $("#download-state").textContent = "";
  $("#report-state").textContent = "";
  if (!wired) {
    $("#download").addEventListener("click", download);
    $("#report-form").addEventListener("submit", report);
    wired = true;
  }
}
