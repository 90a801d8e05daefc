// Place and remove probe points by clicking (or pressing) the gaps between words, saved on the
// server without a reload; the same buttons post the form without this script.

import { postForm } from "../common/form-post.js";

const status = document.querySelector("[data-live-status]");
const pageError = document.querySelector("[data-page-error]");

function showError(message) {
  pageError.textContent = message;
  pageError.hidden = !message;
}

function redraw(section, steps) {
  section.querySelector("[data-step-count]").textContent = String(steps.length);
  const list = section.querySelector("[data-step-list]");
  list.replaceChildren(
    ...steps.map((step) => {
      const item = document.createElement("li");
      const where = document.createElement("span");
      where.className = "muted";
      const ends = step.seconds === null ? "" : `, ends at ${step.seconds.toFixed(2)} s`;
      where.textContent = `(utterance ${step.utterance}${ends})`;
      item.append(`${step.words} `, where);
      return item;
    }),
  );
}

async function toggle(button) {
  const form = button.closest("[data-probe-form]");
  const placed = button.classList.contains("placed");
  const answer = await postForm({
    action: placed ? "probe-remove" : "probe-add",
    utterance: form.elements.utterance.value,
    offset: button.dataset.offset,
  });
  if (!answer.ok) {
    showError(answer.error || "The probe point was not saved.");
    return;
  }
  showError("");
  button.classList.toggle("placed", !placed);
  button.setAttribute("aria-pressed", String(!placed));
  button.value = `${placed ? "add" : "remove"}:${button.dataset.offset}`;
  redraw(button.closest("[data-probe-monologue]"), answer.steps);
  status.textContent = answer.message;
}

document.querySelectorAll("[data-probe-form]").forEach((form) => {
  form.addEventListener("submit", (event) => {
    const button = event.submitter;
    if (!button || !button.classList.contains("probe-gap")) return;
    event.preventDefault();
    toggle(button);
  });
});
