// The cue lane of the annotation page (made through annotator/layers.js): mark intervals of the recording as gaze, gesture or a
// study's own kind at an object, by keyboard ([ ] at the playhead, a kind key, a number key)
// or by dragging; drawn one row per kind under the words. Saving and undo are the page's.

import {
  clamp,
  formatTime,
  interval,
  kindKeys,
  place,
  rowOf,
  snapTimes,
  stepBoundary,
  timeToX,
  xToTime,
} from "./cue-geometry.js";

// How wide a second of the recording is on the lane; a short monologue fills the lane.
const PX_PER_SECOND = 120;
// Shift+arrow moves the playhead this much, between word boundaries.
const FINE_STEP = 0.05;

export class CueLane {
  // data: the page's data (cueLayer: {kinds, duration, utterances, api}, initial.cues);
  // objects: Map id -> {label, colour, key}; objectByCode: Map "Digit1" -> object;
  // enqueue(op): the page's saving; state.readOnly: whether the monologue is submitted.
  constructor({ data, objects, objectByCode, enqueue, state }) {
    const layer = data.cueLayer;
    this.layer = layer;
    this.objects = objects;
    this.objectByCode = objectByCode;
    this.enqueue = enqueue;
    this.readOnly = () => state.readOnly;
    this.created = 0;
    this.kinds = layer.kinds;
    this.keys = kindKeys(this.kinds);
    this.kindByKey = new Map([...this.keys].map(([id, key]) => [key, id]));
    this.times = snapTimes(layer.utterances, layer.duration);
    this.cues = [];
    this.selected = null;
    this.mark = { start: null, end: null };
    this.kind = this.kinds[0]?.id ?? null;
    this.root = document.getElementById("cue-layer");
    this.track = document.getElementById("cue-track");
    this.rowsEl = document.getElementById("cue-rows");
    this.media = document.getElementById("cue-media");
    this.playhead = document.getElementById("cue-playhead");
    this.pendingEl = document.getElementById("cue-pending");
    this.statusEl = document.getElementById("cue-status");
    this.kindButtons = [...this.root.querySelectorAll("[data-cue-kind]")];
    this.drag = null;
    this.message = "";
    this.position = 0;
    this.setUp();
    this.setCues(data.initial.cues);
  }

  get width() {
    return Math.max(this.layer.duration * PX_PER_SECOND, this.track.parentElement.clientWidth - 2);
  }

  // The playhead is the lane's own: a recording served without range requests cannot seek,
  // and marking must work all the same. Playing and scrubbing the player move it.
  get time() {
    return this.position;
  }

  set time(t) {
    this.position = clamp(t, this.layer.duration);
    try {
      this.media.currentTime = this.position;
    } catch {
      // Not seekable yet: the player starts where it can; the lane keeps its place.
    }
    this.renderPlayhead();
  }

  fromMedia() {
    this.position = clamp(this.media.currentTime || 0, this.layer.duration);
    this.renderPlayhead();
  }

  // The cues as the server sends them ({id, kind, object, start, end}).
  setCues(cues = []) {
    this.cues = cues.map((c) => ({ ...c }));
    if (!this.cues.some((c) => c.id === this.selected)) this.selected = null;
  }

  // Apply a queued change to the lane's copy before the server confirms it. A new cue keeps
  // its local id until the page reloads the state: the queue sends the server's in its place.
  applyLocally(op, queue) {
    const same = (c) => c.id === op.id || c.id === queue.resolve(op.id);
    if (op.kind === "create") this.cues.push({ ...op.body, id: op.localId });
    else if (op.kind === "update") Object.assign(this.cues.find(same) || {}, op.body);
    else if (op.kind === "delete") this.cues = this.cues.filter((c) => !same(c));
  }

  selectedCue() {
    return this.cues.find((c) => c.id === this.selected) || null;
  }

  // Whether a click on an object (panel or scene) is meant for the lane.
  takesObject() {
    return Boolean(this.root.contains(document.activeElement) && (this.selectedCue() || this.mark.start != null));
  }

  describe(cue) {
    const kind = this.kinds.find((k) => k.id === cue.kind);
    const object = this.objects.get(cue.object);
    return `${kind?.name ?? "cue"} at ${object?.label ?? "?"}, ${formatTime(cue.start)} to ${formatTime(cue.end)}`;
  }

  say(text) {
    this.message = text;
    this.renderStatus();
  }

  placeAt(t, free) {
    return place(t, { times: this.times, duration: this.layer.duration, free });
  }

  setEdge(edge, free) {
    if (this.readOnly()) return;
    const t = this.placeAt(this.time, free);
    const cue = this.selectedCue();
    if (cue) {
      const start = edge === "start" ? t : cue.start;
      const end = edge === "end" ? t : cue.end;
      if (!(start < end)) { this.say(`A cue must end after it starts (${formatTime(start)} to ${formatTime(end)}).`); return; }
      this.update(cue, edge === "start" ? { start } : { end });
      return;
    }
    this.mark[edge] = t;
    this.message = "";
    this.render();
  }

  chooseKind(kindId) {
    this.kind = kindId;
    const cue = this.selectedCue();
    if (cue && !this.readOnly() && cue.kind !== kindId) this.update(cue, { kind: kindId });
    else this.render();
  }

  chooseObject(object) {
    if (this.readOnly()) return;
    const cue = this.selectedCue();
    if (cue) {
      if (cue.object !== object.id) this.update(cue, { object: object.id });
      return;
    }
    const span = interval(this.mark.start, this.mark.end);
    if (!span) { this.say("Mark the cue first: [ at its start, ] at its end (or drag on the lane)."); return; }
    this.created += 1;
    const localId = `cue-${Date.now()}-${this.created}`;
    const body = { kind: this.kind, object: object.id, start: span.start, end: span.end };
    this.enqueue({ layer: "cue", kind: "create", method: "POST", url: this.layer.api.cues, body, localId });
    // Nothing stays selected, so that [ goes on to mark the next cue rather than move this one.
    this.mark = { start: null, end: null };
    this.selected = null;
    this.message = `Stored: ${this.describe({ ...body, id: localId })}. [ starts the next cue.`;
    this.render();
  }

  update(cue, changes) {
    this.enqueue({ layer: "cue", kind: "update", method: "PATCH", url: this.layer.api.cue, id: cue.id, body: changes });
  }

  removeSelected() {
    const cue = this.selectedCue();
    if (!cue) { this.say("No cue is selected: click one or Tab to it first."); return; }
    if (this.readOnly()) return;
    this.enqueue({ layer: "cue", kind: "delete", method: "DELETE", url: this.layer.api.cue, id: cue.id });
    this.selected = null;
    this.track.focus();
    this.render();
  }

  clear() {
    this.selected = null;
    this.mark = { start: null, end: null };
    this.message = "";
    this.render();
  }

  // Keys pressed in the lane (its player's own aside); returns whether the lane took the key.
  onKey(event) {
    if (!this.root.contains(event.target) || event.target.closest("audio, video")) return false;
    const key = event.key;
    const code = event.code;
    if (key === " " && !event.target.closest("button")) {
      event.preventDefault();
      if (this.media.paused) this.media.play().catch(() => {}); else this.media.pause();
      return true;
    }
    if (key === "ArrowLeft" || key === "ArrowRight") {
      event.preventDefault();
      this.message = "";
      const step = key === "ArrowRight" ? 1 : -1;
      this.time = event.shiftKey ? this.time + step * FINE_STEP : stepBoundary(this.time, this.times, step);
      return true;
    }
    if (code === "BracketLeft" || code === "BracketRight") {
      event.preventDefault();
      this.setEdge(code === "BracketLeft" ? "start" : "end", event.altKey);
      return true;
    }
    if (event.altKey || event.ctrlKey || event.metaKey) return false;
    const object = this.objectByCode.get(code);
    if (object) { event.preventDefault(); this.chooseObject(object); return true; }
    const kindId = key.length === 1 ? this.kindByKey.get(key.toUpperCase()) : undefined;
    if (kindId !== undefined) { event.preventDefault(); this.chooseKind(kindId); return true; }
    if (key === "Delete" || key === "Backspace") { event.preventDefault(); this.removeSelected(); return true; }
    if (key === "Escape") { event.preventDefault(); this.clear(); this.track.focus(); return true; }
    return false;
  }

  setUp() {
    this.track.style.width = `${this.width}px`;
    this.rowsEl.style.setProperty("--cue-rows", String(Math.max(this.kinds.length, 1)));
    this.rowsEl.querySelectorAll(".cue-row-name").forEach((el) => {
      el.style.top = `${Number(el.dataset.row) * 1.9 + 0.1}rem`;
    });
    this.root.querySelectorAll("[data-kind-key]").forEach((el) => {
      el.textContent = this.keys.get(Number(el.dataset.kindKey)) ?? "";
    });
    this.renderWords();
    this.media.addEventListener("timeupdate", () => { if (!this.media.paused) this.fromMedia(); });
    // Scrubbing the player moves the playhead; a recording that cannot seek lands at 0 after
    // each of the lane's own moves, which must not take the playhead back with it.
    this.media.addEventListener("seeked", () => {
      const ranges = this.media.seekable;
      if (!this.media.seeking && ranges.length && ranges.end(ranges.length - 1) > 0) this.fromMedia();
    });
    this.media.addEventListener("play", () => this.follow());
    this.kindButtons.forEach((button) => {
      button.addEventListener("mousedown", (event) => event.preventDefault());
      button.addEventListener("click", () => this.chooseKind(Number(button.dataset.cueKind)));
    });
    this.rowsEl.addEventListener("click", (event) => {
      const el = event.target.closest("[data-cue]");
      if (!el) return;
      const cue = this.cues.find((c) => String(c.id) === el.dataset.cue);
      if (!cue) return;
      this.selected = cue.id;
      this.mark = { start: null, end: null };
      this.kind = cue.kind;
      this.message = "";
      this.render();
      this.rowsEl.querySelector(`[data-cue="${CSS.escape(String(cue.id))}"]`)?.focus();
    });
    // Tab to a cue selects it, as a click does.
    this.rowsEl.addEventListener("focusin", (event) => {
      const el = event.target.closest("[data-cue]");
      if (!el || String(this.selected) === el.dataset.cue) return;
      el.click();
    });
    this.track.addEventListener("mousedown", (event) => {
      if (event.button !== 0 || event.target.closest("[data-cue]")) return;
      event.preventDefault();
      this.track.focus();
      const x = event.clientX - this.track.getBoundingClientRect().left;
      const t = xToTime(x, this.layer.duration, this.width);
      this.drag = { from: t, to: t };
      this.selected = null;
    });
    document.addEventListener("mousemove", (event) => {
      if (!this.drag) return;
      const x = event.clientX - this.track.getBoundingClientRect().left;
      this.drag.to = xToTime(x, this.layer.duration, this.width);
      this.renderPending(this.dragSpan(event.altKey));
    });
    document.addEventListener("mouseup", (event) => {
      if (!this.drag) return;
      const span = this.dragSpan(event.altKey);
      const at = this.drag.to;
      this.drag = null;
      if (span && !this.readOnly()) this.mark = { start: span.start, end: span.end };
      // A click without a drag moves the playhead there, as scrubbing does.
      else this.time = at;
      this.render();
    });
  }

  dragSpan(free) {
    if (!this.drag) return null;
    return interval(this.placeAt(this.drag.from, free), this.placeAt(this.drag.to, free));
  }

  follow() {
    this.fromMedia();
    if (!this.media.paused) window.requestAnimationFrame(() => this.follow());
  }

  renderWords() {
    const row = document.getElementById("cue-words");
    const fragment = document.createDocumentFragment();
    for (const utterance of this.layer.utterances) {
      for (const word of utterance.words) {
        if (word.start == null) continue;
        const el = document.createElement("span");
        el.className = "cue-word";
        el.textContent = word.text;
        el.title = `${word.text} ${formatTime(word.start)}–${formatTime(word.end)}`;
        el.style.left = `${timeToX(word.start, this.layer.duration, this.width)}px`;
        el.style.width = `${timeToX(word.end - word.start, this.layer.duration, this.width)}px`;
        fragment.append(el);
      }
    }
    row.replaceChildren(fragment);
  }

  renderPlayhead() {
    const x = timeToX(this.time, this.layer.duration, this.width);
    this.playhead.style.left = `${x}px`;
    this.playhead.dataset.time = this.time.toFixed(3);
    const scroller = this.track.parentElement;
    if (x < scroller.scrollLeft || x > scroller.scrollLeft + scroller.clientWidth - 20) {
      scroller.scrollLeft = Math.max(0, x - scroller.clientWidth / 3);
    }
    this.renderStatus();
  }

  renderPending(span) {
    const start = span ? span.start : this.mark.start;
    const end = span ? span.end : this.mark.end;
    this.pendingEl.hidden = start == null && end == null;
    if (this.pendingEl.hidden) return;
    const a = start ?? end;
    const b = end ?? start;
    const left = timeToX(Math.min(a, b), this.layer.duration, this.width);
    this.pendingEl.style.left = `${left}px`;
    this.pendingEl.style.width = `${Math.max(2, timeToX(Math.abs(b - a), this.layer.duration, this.width))}px`;
    this.pendingEl.dataset.start = start == null ? "" : start.toFixed(3);
    this.pendingEl.dataset.end = end == null ? "" : end.toFixed(3);
  }

  renderStatus() {
    const kind = this.kinds.find((k) => k.id === this.kind);
    const cue = this.selectedCue();
    let text;
    if (this.message) text = this.message;
    else if (this.readOnly()) text = "Read-only: this monologue is submitted.";
    else if (cue) text = `${this.describe(cue)}: [ and ] move its edges to the playhead, a kind key or a number key changes it, Delete removes it.`;
    else if (this.mark.start != null && this.mark.end != null) {
      const span = interval(this.mark.start, this.mark.end);
      text = span
        ? `${kind?.name ?? "Cue"} ${formatTime(span.start)} to ${formatTime(span.end)}: press the object's number key (a kind key first to change the kind).`
        : "The cue's start and end are the same: move one of them.";
    } else if (this.mark.start != null) text = `Starts at ${formatTime(this.mark.start)}: press ] where it ends.`;
    else text = `Playhead at ${formatTime(this.time)}. Press [ where a ${kind?.name ?? "cue"} starts and ] where it ends, or drag on the lane.`;
    this.statusEl.textContent = text;
  }

  render() {
    const fragment = document.createDocumentFragment();
    for (const cue of [...this.cues].sort((a, b) => a.start - b.start)) {
      const object = this.objects.get(cue.object);
      const el = document.createElement("button");
      el.type = "button";
      el.className = "cue";
      el.dataset.cue = String(cue.id);
      el.dataset.kind = String(cue.kind);
      el.textContent = object?.label ?? "?";
      el.setAttribute("aria-label", this.describe(cue));
      el.setAttribute("aria-pressed", String(cue.id === this.selected));
      el.style.left = `${timeToX(cue.start, this.layer.duration, this.width)}px`;
      el.style.width = `${Math.max(6, timeToX(cue.end - cue.start, this.layer.duration, this.width))}px`;
      el.style.setProperty("--cue-row", String(rowOf(cue.kind, this.kinds)));
      if (object?.colour) el.style.setProperty("--object-colour", object.colour);
      fragment.append(el);
    }
    const focused = document.activeElement?.dataset?.cue;
    this.rowsEl.querySelectorAll("[data-cue]").forEach((el) => el.remove());
    this.rowsEl.append(fragment);
    // Drawing again keeps the keyboard on the cue it was on (or on the lane).
    if (focused) (this.rowsEl.querySelector(`[data-cue="${CSS.escape(focused)}"]`) || this.track).focus();
    this.kindButtons.forEach((button) => {
      button.setAttribute("aria-pressed", String(Number(button.dataset.cueKind) === this.kind));
    });
    this.root.classList.toggle("read-only", this.readOnly());
    this.renderPending(null);
    this.renderPlayhead();
  }
}
