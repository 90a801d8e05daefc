// The distractor scenes page: confirm removals, add many pictures at once without a reload.

import "./confirm.js";
import { setUpBulkUploads } from "../media/bulk-upload.js";
import { csrfToken } from "../common/http.js";

const list = document.querySelector(".distractor-list");
const count = document.querySelector("[data-distractor-count]");
const status = document.querySelector("[data-bulk-summary]");

function added(kind, target, answer) {
  const item = document.createElement("li");
  item.className = "card distractor";
  item.dataset.distractor = answer.distractor;
  const image = document.createElement("img");
  image.src = answer.url;
  image.alt = `Distractor scene ${answer.label}`;
  const label = document.createElement("p");
  label.textContent = answer.label;
  const form = document.createElement("form");
  form.method = "post";
  form.className = "inline-form";
  form.dataset.confirm = `Remove ${answer.label}?`;
  for (const [name, value] of [
    ["csrfmiddlewaretoken", csrfToken()],
    ["action", "distractor-remove"],
    ["distractor", answer.distractor],
  ]) {
    const input = document.createElement("input");
    input.type = "hidden";
    input.name = name;
    input.value = value;
    form.append(input);
  }
  const button = document.createElement("button");
  button.type = "submit";
  button.className = "danger";
  button.textContent = "Remove";
  form.append(button);
  item.append(image, label, form);
  list.append(item);
  const n = list.querySelectorAll("[data-distractor]").length;
  count.textContent = `${n} distractor scene${n === 1 ? "" : "s"}`;
  document.querySelector(".distractor-list + .notice, .card > .notice")?.remove();
}

setUpBulkUploads({ say: (message) => (status.textContent = message), stored: added });
