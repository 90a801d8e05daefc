// Reorder monologues and utterances by drag or keyboard (Alt+Arrow, arrow buttons), saved on
// the server; the same forms work without this script.

import "./confirm.js";
import { postForm } from "../common/form-post.js";
import { setUpBulkUploads } from "../media/bulk-upload.js";
import { setUpRecorders } from "./recorder.js";

const status = document.querySelector("[data-live-status]");
const pageError = document.querySelector("[data-page-error]");

function say(message) {
  status.textContent = message;
}

function showError(message) {
  pageError.textContent = message;
  pageError.hidden = !message;
}

function itemsOf(list) {
  return [...list.children].filter((child) => child.dataset.item);
}

function kindOf(list) {
  return list.dataset.sortable; // "monologue" or "utterance"
}

function renumber(list) {
  const items = itemsOf(list);
  items.forEach((item, index) => {
    const position = index + 1;
    item.querySelectorAll(":scope > .row-head [data-move]").forEach((form) => {
      const delta = Number(form.dataset.move);
      form.querySelector("input[name=position]").value = position + delta;
      form.querySelector("button").disabled =
        (delta < 0 && position === 1) || (delta > 0 && position === items.length);
    });
    if (kindOf(list) === "utterance") {
      const monologue = list.closest("[data-monologue]").dataset.monologue;
      item.dataset.utterance = `${monologue}-${position}`;
    }
  });
}

function applyOrder(list, order) {
  const byId = new Map(itemsOf(list).map((item) => [Number(item.dataset.item), item]));
  for (const id of order) {
    const item = byId.get(id);
    if (item) list.append(item);
  }
  renumber(list);
}

function refocus(focusTarget) {
  if (!focusTarget || !document.contains(focusTarget)) return;
  if (!focusTarget.disabled) {
    focusTarget.focus();
    return;
  }
  // A move button that reached the end is disabled: the other one keeps the focus.
  const other = [...focusTarget.closest("[data-move-buttons]").querySelectorAll("button")].find(
    (button) => !button.disabled,
  );
  if (other) other.focus();
}

// Moves leave one at a time, in the order made: two in flight at once could be applied in the
// other order. The page follows the server's order once the last move is answered.
let moving = Promise.resolve();
let movesWaiting = 0;

function save(...move) {
  movesWaiting += 1;
  moving = moving.then(() => send(...move));
}

async function send(list, item, position, focusTarget, before) {
  const kind = kindOf(list);
  const answer = await postForm({ action: `${kind}-move`, [kind]: item.dataset.item, position });
  movesWaiting -= 1;
  if (!answer.ok) {
    applyOrder(list, before);
    refocus(focusTarget);
    showError(answer.error || "The new order was not saved.");
    return;
  }
  showError("");
  if (movesWaiting) return;
  applyOrder(list, answer.order);
  const now = answer.order.indexOf(Number(item.dataset.item)) + 1;
  say(`Moved to position ${now} of ${answer.order.length}.`);
  refocus(focusTarget);
}

function moveBy(item, delta, focusTarget) {
  const list = item.parentElement;
  const items = itemsOf(list);
  const index = items.indexOf(item);
  const target = index + delta;
  if (target < 0 || target >= items.length) return;
  const before = items.map((i) => Number(i.dataset.item));
  // Move at once so the page answers the key press; the server's order then confirms it.
  if (delta < 0) list.insertBefore(item, items[target]);
  else list.insertBefore(item, items[target].nextSibling);
  renumber(list);
  refocus(focusTarget);
  save(list, item, target + 1, focusTarget, before);
}

document.addEventListener("submit", (event) => {
  const form = event.target.closest("form[data-move]");
  if (!form) return;
  event.preventDefault();
  const item = form.closest("[data-item]");
  moveBy(item, Number(form.dataset.move), form.querySelector("button"));
});

document.addEventListener("keydown", (event) => {
  if (!event.altKey || (event.key !== "ArrowUp" && event.key !== "ArrowDown")) return;
  const item = event.target.closest("[data-item]");
  if (!item) return;
  event.preventDefault();
  moveBy(item, event.key === "ArrowUp" ? -1 : 1, event.target);
});

let dragged = null;
let dragStartOrder = [];

document.addEventListener("dragstart", (event) => {
  const handle = event.target.closest?.("[data-drag-handle]");
  if (!handle) return;
  dragged = handle.closest("[data-item]");
  dragStartOrder = itemsOf(dragged.parentElement).map((i) => Number(i.dataset.item));
  dragged.classList.add("dragging");
  event.dataTransfer.effectAllowed = "move";
  event.dataTransfer.setData("text/plain", dragged.dataset.item);
  event.dataTransfer.setDragImage(dragged, 16, 16);
});

function dropTarget(event) {
  if (!dragged) return null;
  const item = event.target.closest?.("[data-item]");
  // Only siblings: an utterance stays in its monologue, a monologue among monologues.
  if (!item || item === dragged || item.parentElement !== dragged.parentElement) {
    const ancestor = item?.parentElement?.closest?.("[data-item]");
    if (ancestor && ancestor !== dragged && ancestor.parentElement === dragged.parentElement) {
      return ancestor;
    }
    return null;
  }
  return item;
}

document.addEventListener("dragover", (event) => {
  const item = dropTarget(event);
  if (!item) return;
  event.preventDefault();
  event.dataTransfer.dropEffect = "move";
  const box = item.getBoundingClientRect();
  const list = item.parentElement;
  if (event.clientY < box.top + box.height / 2) list.insertBefore(dragged, item);
  else list.insertBefore(dragged, item.nextSibling);
});

document.addEventListener("drop", (event) => {
  if (!dragged) return;
  event.preventDefault();
});

document.addEventListener("dragend", () => {
  if (!dragged) return;
  const item = dragged;
  dragged = null;
  item.classList.remove("dragging");
  const list = item.parentElement;
  const position = itemsOf(list).indexOf(item) + 1;
  const now = itemsOf(list).map((i) => Number(i.dataset.item));
  renumber(list);
  if (now.join() === dragStartOrder.join()) return;
  save(list, item, position, null, dragStartOrder);
});

// A file stored by the bulk upload shows in its utterance's row at once: duration and player.
function stored(kind, target, answer) {
  if (kind === "monologue") {
    const block = document.querySelector(`li[data-item="${target.id}"] [data-recording]`);
    if (!block) return;
    let note = block.querySelector("[data-recording-saved]");
    if (!note) {
      note = document.createElement("p");
      note.className = "notice";
      note.dataset.recordingSaved = "";
      block.prepend(note);
    }
    note.textContent = answer.message;
    return;
  }
  if (kind !== "utterance") return;
  const item = document.querySelector(`li[data-utterance][data-item="${target.id}"]`);
  if (!item) return;
  const badge = item.querySelector("[data-duration]");
  badge.className = "badge ok";
  badge.textContent = `${answer.seconds.toFixed(2)} s`;
  let audio = item.querySelector("audio[data-audio]");
  if (!audio) {
    audio = document.createElement("audio");
    audio.controls = true;
    audio.preload = "none";
    audio.dataset.audio = "";
    item.querySelector(".audio-row").prepend(audio);
  }
  audio.replaceChildren();
  audio.src = answer.url;
}

setUpRecorders({ say, showError, stored });
setUpBulkUploads({ say, stored });
