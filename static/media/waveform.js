// The waveform view: the recording's peaks on a canvas and every word boundary a handle. Drag a
// handle, or focus it and press ← → (Shift: larger steps); P plays the words around it. Each
// change is saved at once; the server keeps it between its neighbours, as the handle does here.

import { postForm } from "../common/form-post.js";
import {
  aroundBoundary,
  boundaries,
  boundaryEdge,
  boundaryLimits,
  clampBoundary,
  formatSeconds,
  timedWords,
} from "./timing.js";

const HEIGHT = 120;
const MAX_WIDTH = 16000; // browsers refuse wider canvases
const STEP = 0.01;
const BIG_STEP = 0.1;
const KEY_SAVE_DELAY = 600; // ms after the last key press

export function setUpWaveform({ root, timing, audio, say, showError }) {
  const canvas = root.querySelector("canvas");
  const layer = root.querySelector("[data-handles]");
  const playButton = root.querySelector("[data-play-around]");
  const selected = root.querySelector("[data-selected]");
  const duration = timing.recording.duration;
  const scale = Math.min(200, MAX_WIDTH / duration); // pixels per second
  const width = Math.ceil(duration * scale);
  const ratio = window.devicePixelRatio || 1;
  const context = canvas.getContext("2d");
  const originals = new Map(timing.utterances.flatMap((u) => u.words.map((w) => [w.id, w])));
  const utteranceOf = new Map(timing.utterances.flatMap((u) => u.words.map((w) => [w.id, u])));
  let words = timedWords(timing.utterances);
  let marks = boundaries(words);
  let peaks = [];
  let perSecond = 100;
  let current = 0; // the boundary last focused
  let stopAt = null;
  let keyTimer = 0;
  let saving = Promise.resolve();

  canvas.width = width * ratio;
  canvas.height = HEIGHT * ratio;
  canvas.style.width = `${width}px`;
  canvas.style.height = `${HEIGHT}px`;
  layer.style.width = `${width}px`;

  function draw() {
    context.setTransform(ratio, 0, 0, ratio, 0, 0);
    context.clearRect(0, 0, width, HEIGHT);
    words.forEach((word, i) => {
      context.fillStyle = i % 2 ? "#e3ebf5" : "#d3e0ef";
      context.fillRect(word.start * scale, 0, (word.end - word.start) * scale, HEIGHT);
    });
    context.fillStyle = "#1f4e79";
    const bar = Math.max(1, scale / perSecond);
    peaks.forEach((peak, i) => {
      const half = Math.max(0.5, (peak / 255) * (HEIGHT / 2 - 4));
      context.fillRect((i / perSecond) * scale, HEIGHT / 2 - half, bar, 2 * half);
    });
  }

  function describe(mark) {
    const starts = mark.right !== null ? words[mark.right] : null;
    const ends = mark.left !== null ? words[mark.left] : null;
    const utterance = utteranceOf.get((starts || ends).id);
    const first = utterance.words.find((w) => w.start != null);
    const last = [...utterance.words].reverse().find((w) => w.start != null);
    const parts = [];
    if (ends) parts.push(`end of “${ends.text}”`);
    if (starts) parts.push(`start of “${starts.text}”`);
    let text = parts.join(", ");
    if (starts && starts.id === first.id) text += ` (utterance ${utterance.order} starts)`;
    else if (ends && ends.id === last.id) text += ` (utterance ${utterance.order} ends)`;
    return { text: text[0].toUpperCase() + text.slice(1), edge: text.includes("(utterance") };
  }

  function place(handle, mark) {
    handle.style.left = `${mark.time * scale}px`;
    handle.setAttribute("aria-valuenow", mark.time.toFixed(3));
    handle.setAttribute("aria-valuetext", formatSeconds(mark.time));
  }

  function render(focus = false) {
    marks = boundaries(words);
    layer.replaceChildren();
    words.forEach((word) => {
      const label = document.createElement("span");
      label.className = "word-label";
      label.textContent = word.text;
      label.style.left = `${word.start * scale}px`;
      label.style.width = `${Math.max(0, (word.end - word.start) * scale)}px`;
      layer.append(label);
    });
    marks.forEach((mark, i) => {
      const { text, edge } = describe(mark);
      const [low, high] = boundaryLimits(words, mark, duration);
      const handle = document.createElement("div");
      handle.className = edge ? "boundary utterance-edge" : "boundary";
      handle.tabIndex = 0;
      handle.dataset.boundary = i;
      handle.setAttribute("role", "slider");
      handle.setAttribute("aria-label", text);
      handle.setAttribute("aria-valuemin", low.toFixed(3));
      handle.setAttribute("aria-valuemax", high.toFixed(3));
      const corrected = (mark.left !== null && words[mark.left].endCorrected) || (mark.right !== null && words[mark.right].startCorrected);
      if (corrected) handle.classList.add("corrected");
      place(handle, mark);
      layer.append(handle);
    });
    current = Math.min(current, marks.length - 1);
    if (focus) layer.querySelector(`[data-boundary="${current}"]`)?.focus();
    showSelected();
  }

  function showSelected() {
    const mark = marks[current];
    if (!mark) return;
    selected.textContent = `${describe(mark).text}: ${formatSeconds(mark.time)}`;
  }

  function apply(mark, time, corrected) {
    mark.time = time;
    for (const [index, edge] of [[mark.left, "end"], [mark.right, "start"]]) {
      if (index === null) continue;
      const word = words[index];
      word[edge] = time;
      const original = originals.get(word.id);
      original[edge] = time;
      if (corrected) word[`${edge}Corrected`] = original[`${edge}Corrected`] = true;
    }
  }

  function send(mark, time, before) {
    const { word, edge } = boundaryEdge(words, mark);
    saving = saving.then(async () => {
      const answer = await postForm({ word, edge, seconds: time }, null, root.dataset.boundaryUrl);
      const index = marks.indexOf(mark);
      if (!answer.ok) {
        apply(mark, before, false);
        render(index === current);
        showError(answer.error || "The boundary was not saved.");
        return;
      }
      showError("");
      const utterance = timing.utterances.find((u) => u.id === answer.utterance.id);
      if (utterance) Object.assign(utterance, { start: answer.utterance.start, end: answer.utterance.end });
      apply(mark, time, true);
      render(document.activeElement?.dataset?.boundary !== undefined);
      say(answer.message);
    });
  }

  function move(mark, time) {
    const clamped = clampBoundary(time, boundaryLimits(words, mark, duration));
    apply(mark, clamped, false);
    const handle = layer.querySelector(`[data-boundary="${marks.indexOf(mark)}"]`);
    if (handle) place(handle, mark);
    draw();
    showSelected();
    return clamped;
  }

  function playAround(mark) {
    const [from, to] = aroundBoundary(words, mark);
    stopAt = to;
    audio.currentTime = from;
    audio.play().catch(() => {
      stopAt = null;
    });
  }

  audio.addEventListener("timeupdate", () => {
    if (stopAt !== null && audio.currentTime >= stopAt) {
      audio.pause();
      stopAt = null;
    }
  });

  let dragging = null;
  layer.addEventListener("pointerdown", (event) => {
    const handle = event.target.closest("[data-boundary]");
    if (!handle) return;
    event.preventDefault();
    current = Number(handle.dataset.boundary);
    handle.focus();
    handle.setPointerCapture(event.pointerId);
    dragging = { mark: marks[current], before: marks[current].time };
  });
  layer.addEventListener("pointermove", (event) => {
    if (!dragging) return;
    const box = layer.getBoundingClientRect();
    move(dragging.mark, (event.clientX - box.left) / scale);
  });
  layer.addEventListener("pointerup", () => {
    if (!dragging) return;
    const { mark, before } = dragging;
    dragging = null;
    if (mark.time !== before) send(mark, mark.time, before);
  });

  // Key presses move a handle at once and are saved together once they pause.
  let pending = null;
  function flush() {
    window.clearTimeout(keyTimer);
    if (!pending) return;
    const { mark, before } = pending;
    pending = null;
    if (mark.time !== before) send(mark, mark.time, before);
  }

  layer.addEventListener("keydown", (event) => {
    const handle = event.target.closest("[data-boundary]");
    if (!handle) return;
    const mark = marks[Number(handle.dataset.boundary)];
    if (event.key === "p" || event.key === "P") {
      event.preventDefault();
      playAround(mark);
      return;
    }
    const delta = { ArrowLeft: -1, ArrowDown: -1, ArrowRight: 1, ArrowUp: 1 }[event.key];
    if (!delta) return;
    event.preventDefault();
    if (pending && pending.mark !== mark) flush();
    if (!pending) pending = { mark, before: mark.time };
    move(mark, mark.time + delta * (event.shiftKey ? BIG_STEP : STEP));
    window.clearTimeout(keyTimer);
    keyTimer = window.setTimeout(flush, KEY_SAVE_DELAY);
  });
  layer.addEventListener("focusout", flush);
  layer.addEventListener("focusin", (event) => {
    const handle = event.target.closest("[data-boundary]");
    if (!handle) return;
    current = Number(handle.dataset.boundary);
    showSelected();
  });
  playButton.addEventListener("click", () => playAround(marks[current]));

  render();
  draw();
  fetch(root.dataset.peaksUrl, { headers: { Accept: "application/json" }, credentials: "same-origin" })
    .then((response) => response.json())
    .then((data) => {
      if (data.error) throw new Error(data.error);
      peaks = data.peaks;
      perSecond = data.perSecond;
      draw();
      root.dataset.drawn = "";
    })
    .catch((error) => showError(error.message || "The waveform could not be loaded."));
}
