// Annotation page: underline spans, link them to scene objects, mark topics, save at once.

import { mentionFromServer, spanForServer } from "./offsets.js";
import { WORDS, overlapProblem, segments, snapToWords, textOffset } from "./spans.js";
import { sendJson } from "../common/http.js";
import { SaveQueue } from "./sync.js";
import { setupGuidelines } from "./panel.js";
import { describe, focusNote, setupMentionList, showTip } from "./mention-list.js";
import { Suggestions } from "./suggestions.js";
import { layerFactories } from "./layers.js";

const data = JSON.parse(document.getElementById("annotator-data").textContent);
const objects = new Map(data.objects.map((o) => [o.id, o]));
const objectByCode = new Map(data.objects.filter((o) => o.key).map((o) => [`Digit${o.key}`, o]));
const utterances = new Map(data.utterances.map((u) => [u.id, u]));

// The page keeps offsets in UTF-16 code units; the server's are code points (offsets.js).
function fromServer(mention) {
  return mentionFromServer(mention, utterances.get(mention.utterance).text);
}

const state = {
  mentions: data.initial.mentions.map(fromServer),
  readOnly: data.initial.state === "submitted",
  canUndo: data.initial.can_undo,
  canRedo: data.initial.can_redo,
  selected: null,
  pending: null,
  hover: null,
  next: data.next,
};
let localCounter = 0;
let mouseDown = false;
// Only Tab is the annotator going to an utterance: focus that a closing dialog gives back, or
// that the page moves while drawing (the mention list keeping the keyboard's place), is not.
let tabbing = false;
// The text waits for the mouse button to be released before it is drawn again (render).
let textStale = false;

const statusEl = document.getElementById("save-status");
const errorEl = document.getElementById("error-box");
const hintEl = document.getElementById("hint");
const undoButton = document.getElementById("undo-button");
const redoButton = document.getElementById("redo-button");
const submitButton = document.getElementById("submit-button");
const toggleGuidelines = setupGuidelines();
const firstHint = hintEl.textContent;
const suggestions = new Suggestions({
  data, utterances, objects,
  mentions: () => state.mentions,
  // The accepted mention is selected, so T marks it as topic while Enter goes on to the next.
  accept(item, objectIds) { createMention(item, objectIds, true); },
  // Going to a suggestion leaves the annotator's own selection: the keys act on one thing.
  onActivate() {
    state.selected = null;
    state.pending = null;
    window.getSelection()?.removeAllRanges();
  },
  // New suggestions wait while words are being selected: rebuilding the text would drop them.
  onChange() {
    const selection = window.getSelection();
    const selecting = mouseDown || state.pending || (selection && !selection.isCollapsed);
    if (!selecting) render();
  },
});

// The cue lane (static/cues/), on the pages that have one.
const makeCueLane = data.cueLayer?.ready && layerFactories.get("cue");
const cueLane = makeCueLane ? makeCueLane({ data, objects, objectByCode, enqueue, state }) : null;

function showError(message) {
  errorEl.textContent = message;
  errorEl.hidden = !message;
}

const queue = new SaveQueue({
  storageKey: `givenness.annotator.queue.${data.user}.${data.monologue}`,
  onStatus(kind, text) {
    statusEl.dataset.state = kind;
    statusEl.textContent = text;
  },
  onDone(op, payload) {
    if (op.kind === "create" && payload?.mention) {
      const local = state.mentions.find((m) => m.id === op.localId);
      if (local) local.id = payload.mention.id;
      if (state.selected === op.localId) state.selected = payload.mention.id;
    }
    if (payload && "can_undo" in payload) {
      state.canUndo = payload.can_undo;
      state.canRedo = payload.can_redo;
    }
    if (payload?.mentions) resync(payload);
    // What was just linked may be suggested elsewhere now (and an undone link no longer).
    if (!queue.pending) suggestions.reload(200);
    render();
  },
  onRejected(op, message) {
    showError(message);
    refresh();
  },
});

// Apply a queued change to the page's copy of the mentions, before the server confirms it.
function applyLocally(op) {
  if (op.layer) return cueLane?.applyLocally(op, queue);
  if (op.kind === "create") {
    // A queued body is the server's, offsets in code points (it may come from localStorage).
    state.mentions.push({ ...fromServer(op.body), objects: [...op.body.objects], id: op.localId });
  } else if (op.kind === "update") {
    const mention = state.mentions.find((m) => m.id === op.id || m.id === queue.resolve(op.id));
    if (mention) Object.assign(mention, op.body);
  } else if (op.kind === "delete") {
    state.mentions = state.mentions.filter((m) => m.id !== op.id && m.id !== queue.resolve(op.id));
  }
}

function resync(serverState) {
  state.mentions = serverState.mentions.map(fromServer);
  state.readOnly = serverState.state === "submitted";
  state.canUndo = serverState.can_undo;
  state.canRedo = serverState.can_redo;
  cueLane?.setCues(serverState.cues);
  queue.items.forEach(applyLocally);
  if (!state.mentions.some((m) => m.id === state.selected)) state.selected = null;
}

async function refresh() {
  try {
    const response = await fetch(data.api.state, { credentials: "same-origin" });
    if (response.ok) resync(await response.json());
  } catch {
    // Offline: the page keeps its own copy until the queue can be sent.
  }
  render();
}

function enqueue(op) {
  if (state.readOnly) return;
  showError("");
  applyLocally(op);
  queue.push(op);
  render();
}

function createMention(pending, objectIds, suggested = false) {
  const utterance = utterances.get(pending.utterance);
  const problem = overlapProblem(state.mentions, pending.utterance, pending.start, pending.end);
  if (problem) { showError(problem); return; }
  localCounter += 1;
  const localId = `new-${Date.now()}-${localCounter}`;
  const body = {
    utterance: pending.utterance,
    ...spanForServer(utterance.text, pending.start, pending.end),
    text: utterance.text.slice(pending.start, pending.end),
    objects: objectIds,
    is_topic: false,
    suggested,
  };
  enqueue({ kind: "create", method: "POST", url: data.api.mentions, body, localId });
  // Reading on, the next suggestion is pointed out; Enter goes to it.
  if (!suggested) suggestions.pointNext(pending, state.mentions, state.readOnly);
  state.pending = null;
  state.selected = localId;
  window.getSelection()?.removeAllRanges();
  render();
}

function selectedMention() {
  return state.mentions.find((m) => m.id === state.selected) || null;
}

function updateMention(mention, changes) {
  enqueue({ kind: "update", method: "PATCH", url: data.api.mention, id: mention.id, body: changes });
}

// Say why a key changed nothing: it acts only on what the annotator selected or went to.
function nothingSelected(key) {
  if (state.readOnly) return;
  const offered = suggestions.activeItem(state.mentions, state.readOnly);
  if (offered) { hintEl.textContent = `${key} acts on a mention: Enter accepts the suggestion first.`; return; }
  const next = suggestions.nextItem(state.mentions, state.readOnly) ? " (Enter goes to the suggestion pointed out)" : "";
  hintEl.textContent = `Nothing is selected, so ${key} changed nothing: select words or click an underline or a suggestion first${next}.`;
}

function chooseObject(object, { add = false } = {}) {
  if (state.readOnly) return;
  if (cueLane?.takesObject()) { cueLane.chooseObject(object); return; }
  if (state.pending) { createMention(state.pending, [object.id]); return; }
  if (!add && suggestions.activeItem(state.mentions, state.readOnly)) { suggestions.acceptActive([object.id]); return; }
  const mention = selectedMention();
  if (!mention) { nothingSelected(object.key ? `key ${object.key}` : "the object"); return; }
  let ids = [object.id];
  if (add) {
    ids = mention.objects.includes(object.id)
      ? mention.objects.filter((id) => id !== object.id)
      : [...mention.objects, object.id];
    if (!ids.length) { showError("A mention needs at least one object; press Delete to remove it."); return; }
  }
  updateMention(mention, { objects: ids });
}

function toggleTopic() {
  const mention = selectedMention();
  if (!mention) nothingSelected("T");
  else if (!state.readOnly) updateMention(mention, { is_topic: !mention.is_topic });
}

function toggleUnsure() {
  const mention = selectedMention();
  if (!mention) nothingSelected("U");
  else if (!state.readOnly) updateMention(mention, { is_unsure: !mention.is_unsure });
}

function selectById(id) {
  const mention = state.mentions.find((m) => String(m.id) === id);
  if (!mention) return;
  state.selected = mention.id;
  state.pending = null;
  window.getSelection()?.removeAllRanges();
  render();
}

// Point at a mention from its list item: highlight it and its objects, tip under its underline.
function hoverFromList(id, anchor) {
  state.hover = id ? { mention: id } : null;
  renderHover();
  const mention = id && state.mentions.find((m) => String(m.id) === id);
  if (mention) showTip(anchor(), [mention], objects); else renderTip();
}

const renderList = setupMentionList({ objects, onSelect: selectById, onChange: updateMention, onHover: hoverFromList });

// The line under the title says what to do next, from the state alone, so it never goes stale.
function renderHint() {
  const mention = selectedMention();
  const pending = state.pending;
  const offered = suggestions.activeItem(state.mentions, state.readOnly);
  if (state.readOnly) {
    hintEl.textContent = `${mention ? `${describe(mention, objects)}. ` : ""}Read-only: this monologue is submitted.`;
  } else if (pending) {
    const words = utterances.get(pending.utterance).text.slice(pending.start, pending.end);
    hintEl.textContent = `“${words}”: press a number key or click an object.`;
  } else if (mention) {
    hintEl.textContent = `${describe(mention, objects)}: a number key relinks it, T marks the topic, U unsure, N a note, Delete removes it.`;
  } else if (offered) {
    hintEl.textContent = `Suggested ${suggestions.describe(offered)}: Enter accepts it, a number key links it to that object instead, Esc rejects it.`;
  } else {
    hintEl.textContent = firstHint;
  }
}

// With the word cursor on an underline, the tip names the mentions under it.
function renderTip() {
  if (state.hover) return;
  const p = state.pending;
  const covering = p ? state.mentions
    .filter((m) => m.utterance === p.utterance && m.start <= p.start && p.end <= m.end)
    .sort((a, b) => (a.end - a.start) - (b.end - b.start)) : [];
  showTip(document.querySelector(".mention.pending"), covering, objects);
}

function renderNext() {
  document.getElementById("next-monologue").hidden = !state.next;
  document.getElementById("all-submitted").hidden = Boolean(state.next);
  if (!state.next) return;
  document.getElementById("next-link").href = state.next.url;
  document.getElementById("next-title").textContent = state.next.title;
}

function deleteSelected(key) {
  const mention = selectedMention();
  if (!mention) { nothingSelected(key); return; }
  if (state.readOnly) return;
  enqueue({ kind: "delete", method: "DELETE", url: data.api.mention, id: mention.id });
  state.selected = null;
  render();
}

function history(kind) {
  if (state.readOnly) return;
  if (queue.pending && queue.failures) { showError("Undo and redo wait until the connection is back."); return; }
  queue.push({ kind, method: "POST", url: kind === "undo" ? data.api.undo : data.api.redo });
}

// Turn the browser selection into a pending span snapped to whole words.
function captureSelection() {
  if (state.readOnly || !data.mentionsLayer) return;
  const selection = window.getSelection();
  if (!selection || selection.isCollapsed || !selection.rangeCount) return;
  const range = selection.getRangeAt(0);
  const startEl = range.startContainer.parentElement?.closest(".utterance-text") ||
    (range.startContainer.closest && range.startContainer.closest(".utterance-text"));
  if (!startEl) return;
  const utteranceId = Number(startEl.dataset.utterance);
  const text = utterances.get(utteranceId).text;
  const start = textOffset(startEl, range.startContainer, range.startOffset);
  const end = startEl.contains(range.endContainer)
    ? textOffset(startEl, range.endContainer, range.endOffset)
    : text.length;
  const snapped = snapToWords(text, start, end);
  if (!snapped) return;
  state.pending = { utterance: utteranceId, ...snapped };
  state.selected = null;
  // The browser's own selection stays on screen; rebuilding the text now would drop it and
  // stop a keyboard selection (Shift+arrows) from growing further.
  document.querySelectorAll(".mention.selected").forEach((el) => el.classList.remove("selected"));
  document.querySelectorAll("[data-object].linked").forEach((el) => el.classList.remove("linked"));
  renderList(state);
  renderHint();
}

// Keyboard selection: arrows move a one-word span, Shift+arrows grow or shrink it by words.
function moveWordCursor(paragraph, key, extend) {
  if (state.readOnly || !data.mentionsLayer) return;
  let id = Number(paragraph.dataset.utterance);
  if (key === "ArrowUp" || key === "ArrowDown") {
    const all = [...document.querySelectorAll(".utterance-text")];
    const next = all[all.indexOf(paragraph) + (key === "ArrowDown" ? 1 : -1)];
    if (!next) return;
    next.focus();
    id = Number(next.dataset.utterance);
    state.pending = null;
  }
  const text = utterances.get(id).text;
  const words = [...text.matchAll(WORDS)].map((m) => ({ start: m.index, end: m.index + m[0].length }));
  if (!words.length) return;
  const current = state.pending?.utterance === id ? state.pending : null;
  let span;
  if (!current) {
    span = words[0];
  } else if (extend) {
    const ends = words.filter((w) => w.start >= current.start);
    const index = ends.findIndex((w) => w.end === current.end);
    const target = ends[Math.max(0, Math.min(ends.length - 1, index + (key === "ArrowRight" ? 1 : -1)))];
    span = { start: current.start, end: target.end };
  } else {
    const index = words.findIndex((w) => w.start === current.start);
    span = words[Math.max(0, Math.min(words.length - 1, index + (key === "ArrowRight" ? 1 : key === "ArrowLeft" ? -1 : 0)))];
  }
  state.pending = { utterance: id, start: span.start, end: span.end };
  state.selected = null;
  window.getSelection()?.removeAllRanges();
  render();
}

function underline(el, mentionList) {
  const colours = [];
  for (const m of mentionList) {
    for (const id of m.objects) {
      const colour = objects.get(id)?.colour;
      if (colour && !colours.includes(colour)) colours.push(colour);
    }
  }
  if (!colours.length) return;
  // One 3px band per object, stacked below the text, so "the two tubes" shows both colours.
  el.style.backgroundImage = colours.map((c) => `linear-gradient(${c}, ${c})`).join(",");
  el.style.backgroundSize = colours.map(() => "100% 3px").join(",");
  el.style.backgroundPosition = colours.map((_, i) => `0 calc(100% - ${i * 4}px)`).join(",");
  el.style.paddingBottom = `${colours.length * 4}px`;
}

function renderUtterance(p) {
  const id = Number(p.dataset.utterance);
  const text = utterances.get(id).text;
  const mentions = state.mentions.filter((m) => m.utterance === id);
  const pending = state.pending?.utterance === id ? state.pending : null;
  const shown = [...mentions, ...suggestions.pseudoMentions(id, state.mentions, state.readOnly)];
  const parts = segments(text, pending ? [...shown, { ...pending, objects: [], pending: true, id: "pending" }] : shown);
  const fragment = document.createDocumentFragment();
  for (const part of parts) {
    const real = part.mentions.filter((m) => !m.pending && !m.suggestion);
    if (!part.mentions.length) { fragment.append(part.text); continue; }
    const span = document.createElement("span");
    span.className = "mention";
    span.textContent = part.text;
    span.dataset.mentions = real.map((m) => m.id).join(" ");
    underline(span, real);
    if (part.mentions.some((m) => m.pending)) span.classList.add("pending");
    suggestions.decorate(span, part);
    for (const m of real) {
      if (m.is_topic) {
        span.classList.add("topic");
        if (m.start === part.start) span.classList.add("topic-start");
        if (m.end === part.end) span.classList.add("topic-end");
      }
      if (m.id === state.selected) span.classList.add("selected");
    }
    fragment.append(span);
  }
  p.replaceChildren(fragment);
}

function render() {
  // A save answered while words are being dragged over must not rebuild the text: the browser
  // would lose the selection's start and the span would begin at the utterance's start.
  textStale = mouseDown;
  // Keys act on one thing: the annotator's own selection, or else the suggestion gone to.
  if (state.pending || selectedMention()) suggestions.active = null;
  if (!mouseDown) document.querySelectorAll(".utterance-text").forEach(renderUtterance);
  const counts = new Map();
  for (const m of state.mentions) for (const id of m.objects) counts.set(id, (counts.get(id) || 0) + 1);
  const selected = selectedMention();
  document.querySelectorAll("[data-object]").forEach((el) => {
    const id = Number(el.dataset.object);
    el.classList.toggle("unmentioned", !counts.get(id));
    el.classList.toggle("linked", Boolean(selected?.objects.includes(id)));
  });
  document.querySelectorAll("[data-count]").forEach((el) => {
    el.textContent = String(counts.get(Number(el.dataset.count)) || 0);
  });
  document.body.classList.toggle("read-only", state.readOnly);
  document.getElementById("readonly-notice").hidden = !state.readOnly;
  undoButton.disabled = state.readOnly || !state.canUndo;
  redoButton.disabled = state.readOnly || !state.canRedo;
  submitButton.disabled = state.readOnly;
  renderList(state);
  renderHint();
  renderNext();
  suggestions.renderBar(state.mentions, state.readOnly);
  renderHover();
  renderTip();
  cueLane?.render();
}

// Cross-highlight without rebuilding the text, so a selection being dragged survives.
function renderHover() {
  const hovered = state.hover?.mention ? state.mentions.find((m) => String(m.id) === String(state.hover.mention)) : null;
  const objectId = state.hover?.object;
  document.querySelectorAll("[data-object]").forEach((el) => {
    const id = Number(el.dataset.object);
    el.classList.toggle("hot", objectId === id || Boolean(hovered?.objects.includes(id)));
  });
  const hotIds = new Set(
    objectId ? state.mentions.filter((m) => m.objects.includes(objectId)).map((m) => String(m.id))
      : hovered ? [String(hovered.id)] : [],
  );
  document.querySelectorAll(".mention").forEach((el) => {
    const ids = el.dataset.mentions ? el.dataset.mentions.split(" ") : [];
    el.classList.toggle("hot", ids.some((id) => hotIds.has(id)));
  });
}

function mentionIdsAt(el) {
  const span = el.closest?.(".mention");
  if (!span || !span.dataset.mentions) return [];
  return span.dataset.mentions.split(" ").map((v) => (/^\d+$/.test(v) ? Number(v) : v));
}

// The parts of the text's section that are not words: their clicks and drags select nothing.
const BESIDE_WORDS = ".mention-list, .ann-dock, .cue-layer";

function setupEvents() {
  const text = document.querySelector(".ann-text");
  text.addEventListener("mousedown", (event) => { if (!event.target.closest(".ann-dock, .cue-layer")) mouseDown = true; });
  document.addEventListener("mouseup", () => {
    if (!mouseDown) return;
    mouseDown = false;
    setTimeout(() => {
      captureSelection();
      // A drag keeps the browser's selection on screen; a plain click may draw the text now.
      if (textStale && window.getSelection()?.isCollapsed !== false) render();
    }, 0);
  });
  text.addEventListener("click", (event) => {
    if (event.target.closest(BESIDE_WORDS)) return;
    const selection = window.getSelection();
    if (selection && !selection.isCollapsed) return;
    const ids = mentionIdsAt(event.target);
    const suggested = event.target.closest?.("[data-suggestion]");
    // The innermost mention comes first; clicking it again steps out to the enclosing one.
    if (suggested && !ids.length) {
      suggestions.activate(suggested.dataset.suggestion);
    } else if (ids.length) {
      const index = ids.indexOf(state.selected);
      state.selected = ids[(index + 1) % ids.length];
      state.pending = null;
    } else {
      // A click beside the words leaves everything: no key acts until something is chosen.
      state.selected = null;
      state.pending = null;
      suggestions.active = null;
    }
    render();
  });
  text.addEventListener("mouseover", (event) => {
    if (event.target.closest(BESIDE_WORDS)) return;
    const ids = mentionIdsAt(event.target);
    state.hover = ids.length ? { mention: ids[0] } : null;
    renderHover();
    const shown = ids.map((id) => state.mentions.find((m) => m.id === id)).filter(Boolean);
    if (shown.length) showTip(event.target.closest(".mention"), shown, objects); else renderTip();
  });
  text.addEventListener("mouseleave", () => { state.hover = null; renderHover(); renderTip(); });
  // Tab to an utterance goes to its first suggestion: the keys act on it.
  document.addEventListener("keydown", (event) => { tabbing = event.key === "Tab"; }, true);
  document.addEventListener("keyup", () => { tabbing = false; }, true);
  text.addEventListener("focusin", (event) => {
    const paragraph = event.target.closest(".utterance-text");
    if (!paragraph || !tabbing || state.pending) return;
    const id = Number(paragraph.dataset.utterance);
    const current = suggestions.activeItem(state.mentions, state.readOnly);
    if (current?.utterance === id) return;
    if (suggestions.activateFirst(id, state.mentions, state.readOnly)) render();
  });
  document.querySelectorAll(".object-panel [data-object], .scene [data-object]").forEach((el) => {
    const object = objects.get(Number(el.dataset.object));
    el.addEventListener("mousedown", (event) => event.preventDefault());
    el.addEventListener("click", (event) => chooseObject(object, { add: event.shiftKey }));
    el.addEventListener("mouseenter", () => { state.hover = { object: object.id }; renderHover(); });
    el.addEventListener("mouseleave", () => { state.hover = null; renderHover(); });
  });
  document.querySelectorAll(".swatch, .object").forEach((el) => {
    if (el.dataset.colour) el.style.setProperty("--object-colour", el.dataset.colour);
  });
  undoButton.addEventListener("click", () => history("undo"));
  redoButton.addEventListener("click", () => history("redo"));
  document.getElementById("help-button").addEventListener("click", () => document.getElementById("help-dialog").showModal());
  setupSubmit();
  document.addEventListener("selectionchange", () => {
    const selection = window.getSelection();
    if (mouseDown) return;
    if (selection && !selection.isCollapsed && selection.anchorNode?.parentElement?.closest(".utterance-text")) {
      clearTimeout(setupEvents.timer);
      // Keyboard selections (Shift+arrows) end without a mouseup.
      setupEvents.timer = setTimeout(captureSelection, 250);
    }
  });
  document.addEventListener("keydown", onKey);
}

function onKey(event) {
  if (event.target.closest("input, textarea, select") || document.querySelector("dialog[open]")) return;
  const key = event.key;
  if ((event.ctrlKey || event.metaKey) && (key === "z" || key === "Z")) {
    event.preventDefault();
    history(event.shiftKey ? "redo" : "undo");
    return;
  }
  if ((event.ctrlKey || event.metaKey) && (key === "y" || key === "Y")) {
    event.preventDefault();
    history("redo");
    return;
  }
  if (cueLane?.onKey(event)) return; // on the lane its keys come first
  if (event.ctrlKey || event.metaKey || event.altKey) return;
  if (key.startsWith("Arrow") && event.target.closest(".utterance-text")) {
    event.preventDefault();
    moveWordCursor(event.target.closest(".utterance-text"), key, event.shiftKey);
    return;
  }
  // A focused mention in the list or a button takes its own keys before the offered suggestion.
  const onControl = event.target.closest("button, a");
  if (!state.pending && !onControl && suggestions.onKey(event, objectByCode)) return;
  const object = objectByCode.get(event.code);
  if (object) { event.preventDefault(); chooseObject(object, { add: event.shiftKey }); return; }
  if (key === "t" || key === "T") { event.preventDefault(); toggleTopic(); }
  else if (key === "u" || key === "U") { event.preventDefault(); toggleUnsure(); }
  else if (key === "n" || key === "N") { event.preventDefault(); if (selectedMention()) focusNote(); else nothingSelected("N"); }
  else if (key === "Delete" || key === "Backspace") { event.preventDefault(); deleteSelected(key); }
  else if (key === "Escape") {
    state.selected = null;
    state.pending = null;
    suggestions.next = null;
    window.getSelection()?.removeAllRanges();
    render();
  }
  else if (key === "?") { document.getElementById("help-dialog").showModal(); }
  else if (key === "g" || key === "G") { toggleGuidelines(); }
}

function problemList(title, rows, describe) {
  if (!rows.length) return null;
  const section = document.createElement("section");
  section.className = "submit-problem";
  const heading = document.createElement("h3");
  heading.textContent = title;
  const list = document.createElement("ul");
  for (const row of rows) {
    const item = document.createElement("li");
    item.textContent = describe(row);
    list.append(item);
  }
  section.append(heading, list);
  return section;
}

function setupSubmit() {
  const dialog = document.getElementById("submit-dialog");
  const problems = document.getElementById("submit-problems");
  const confirm = document.getElementById("submit-confirm");
  submitButton.addEventListener("click", async () => {
    if (queue.pending) { showError("Wait until every change is saved, then submit."); return; }
    let checks;
    try {
      const response = await fetch(data.api.checks, { credentials: "same-origin" });
      checks = await response.json();
    } catch {
      showError("The server cannot be reached; submit when the connection is back.");
      return;
    }
    const parts = [
      problemList("Utterances with mentions but no topic", checks.missing_topic,
        (row) => `${row.utterance}. ${row.text}`),
      problemList(`Utterances with more than ${checks.max_topics} topics`, checks.too_many_topics,
        (row) => `${row.utterance}. ${row.text} (${row.topics} topics)`),
    ].filter(Boolean);
    problems.replaceChildren(...parts);
    confirm.textContent = parts.length ? "Submit anyway" : "Submit";
    dialog.showModal();
  });
  document.getElementById("submit-cancel").addEventListener("click", () => dialog.close());
  confirm.addEventListener("click", async () => {
    confirm.disabled = true;
    try {
      const response = await sendJson(data.api.submit);
      const payload = await response.json().catch(() => ({}));
      if (response.ok) {
        state.next = payload.next ?? null;
        resync(payload);
        dialog.close();
        render();
        // The way on is the next monologue, or back to the list when every one is submitted.
        document.querySelector(state.next ? "#next-link" : "#all-submitted a").focus();
      }
      else showError(payload.detail || "The monologue could not be submitted.");
    } catch {
      showError("The server cannot be reached; submit when the connection is back.");
    } finally {
      confirm.disabled = false;
    }
  });
}

queue.items.forEach(applyLocally);
setupEvents();
// Coming back with the Back button may show a cached page; ask the server what is saved.
window.addEventListener("pageshow", (event) => { if (event.persisted) refresh(); });
render();
if (queue.pending) queue.run();
suggestions.reload();
