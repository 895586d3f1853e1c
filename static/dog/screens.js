// The study pages' screens (sections with ids screen-NAME, one shown at a time), the error banner and the
// "you cannot take part" screen; both the dog page and the robot study's page use them.

const $ = (sel) => document.querySelector(sel);

export function show(name) {
  const changed = document.body.dataset.screen !== name;
  document.querySelectorAll(".screen").forEach((s) => { s.hidden = s.id !== `screen-${name}`; });
  document.body.dataset.screen = name;
  if (changed) {  // a new trial on the trial screen keeps the page where it is
    window.scrollTo(0, 0);
    $(`#screen-${name} h2`)?.focus({ preventScroll: true });
  }
}

export function showError(message) {
  $("#error-text").textContent = message;
  $("#error-banner").hidden = false;
}

export function blocked([title, text]) {
  $("#blocked-title").textContent = title;
  $("#blocked-text").textContent = text;
  show("blocked");
}
