// Suggestions of the annotation page: dashed underlines of likely mentions, each accepted or
// rejected on its own (never in bulk); one counts only once accepted. Keys act only on the
// suggestion the annotator went to (a click, Tab to its utterance, Enter on the one pointed out
// next): pointing one out changes nothing.

import { sendJson } from "../common/http.js";
import { mentionFromServer, spanForServer } from "./offsets.js";

export class Suggestions {
  constructor({ data, utterances, objects, mentions, accept, onActivate, onChange }) {
    this.url = data.api.suggestions;
    this.rejectUrl = data.api.reject;
    this.enabled = Boolean(data.suggestions);
    this.utterances = utterances;
    this.objects = objects;
    this.mentions = mentions;
    this.accept = accept;
    this.onActivate = onActivate;
    this.rejected = new Set();
    this.onChange = onChange;
    this.items = [];
    // The suggestion the keys act on, and the one pointed out as next (the keys leave it alone).
    this.active = null;
    this.next = null;
    this.bar = document.getElementById("suggestion-bar");
    this.timer = null;
    this.bar?.addEventListener("click", (event) => {
      const button = event.target.closest("button");
      if (!button) return;
      if (button.dataset.suggestionAccept !== undefined) this.acceptActive();
      else if (button.dataset.suggestionReject !== undefined) this.rejectActive();
      else if (button.dataset.suggestionGo !== undefined) this.goNext();
    });
  }

  // Ask the server again, a moment after the last change (its lexicon learns from each link).
  reload(delay = 0) {
    if (!this.enabled) return;
    document.body.dataset.suggestions = "loading";
    clearTimeout(this.timer);
    this.timer = setTimeout(() => this.load(), delay);
  }

  async load() {
    try {
      const response = await fetch(this.url, { credentials: "same-origin" });
      if (!response.ok) throw new Error(String(response.status));
      const payload = await response.json();
      this.enabled = payload.enabled;
      const [activeKey, nextKey] = [this.active, this.next];
      this.items = payload.suggestions.map((s) => {
        const item = mentionFromServer(s, this.utterances.get(s.utterance).text);
        return { ...item, key: `${s.utterance}:${s.start}:${s.end}` };
      }).filter((s) => !this.rejected.has(s.key));
      this.active = this.items.some((s) => s.key === activeKey) ? activeKey : null;
      this.next = this.items.some((s) => s.key === nextKey) ? nextKey : null;
    } catch {
      // Offline: the page works on without suggestions.
    } finally {
      document.body.dataset.suggestions = "ready";
    }
    this.onChange();
  }

  // The suggestions still to decide on: none under a mention of the page, none while read-only.
  visible(mentions, readOnly) {
    if (readOnly || !this.enabled) return [];
    return this.items.filter((s) => !mentions.some(
      (m) => m.utterance === s.utterance && s.start < m.end && m.start < s.end));
  }

  activeItem(mentions, readOnly) {
    return this.visible(mentions, readOnly).find((s) => s.key === this.active) || null;
  }

  nextItem(mentions, readOnly) {
    return this.visible(mentions, readOnly).find((s) => s.key === this.next) || null;
  }

  // Make the first suggestion of utterance the one keys act on (the annotator went to it).
  activateFirst(utteranceId, mentions, readOnly) {
    const found = this.visible(mentions, readOnly).find((s) => s.utterance === utteranceId);
    if (found) this.activate(found.key); else this.active = null;
    return Boolean(found);
  }

  // Make a suggestion the annotator went to the one keys act on, instead of any selection.
  activate(key) {
    this.active = key;
    this.next = null;
    this.onActivate();
  }

  // Point out the first suggestion after a position (a mention just made), in reading order.
  pointNext(after, mentions, readOnly) {
    const order = [...this.utterances.keys()];
    const u = order.indexOf(after.utterance);
    const next = this.visible(mentions, readOnly)
      .filter((s) => s.key !== after.key)
      .sort((a, b) => order.indexOf(a.utterance) - order.indexOf(b.utterance) || a.start - b.start)
      .find((s) => order.indexOf(s.utterance) > u || (s.utterance === after.utterance && s.start >= after.end));
    this.next = next ? next.key : null;
  }

  // Go to the suggestion pointed out: from now on the keys act on it.
  goNext() {
    if (!this.nextItem(this.mentions(), false)) return false;
    this.activate(this.next);
    this.onChange();
    return true;
  }

  acceptActive(objectIds) {
    const item = this.items.find((s) => s.key === this.active);
    if (!item) return;
    this.active = null;
    this.accept(item, objectIds || item.objects);
    this.pointNext(item, this.mentions(), false);
    this.items = this.items.filter((s) => s !== item);
    this.onChange();
  }

  async rejectActive() {
    const item = this.items.find((s) => s.key === this.active);
    if (!item) return;
    this.active = null;
    this.pointNext(item, this.mentions(), false);
    this.items = this.items.filter((s) => s !== item);
    this.rejected.add(item.key);
    this.onChange();
    const text = this.utterances.get(item.utterance).text;
    try {
      await sendJson(this.rejectUrl, {
        body: { utterance: item.utterance, ...spanForServer(text, item.start, item.end), text: item.text },
      });
    } catch {
      // Offline: it stays hidden on this page and comes back after a reload, still unaccepted.
    }
  }

  // Keys while no words are selected: Enter, a number or Esc on the suggestion gone to, or
  // Enter to go to the one pointed out.
  onKey(event, objectByCode) {
    if (!this.active) {
      if (event.key !== "Enter" || !this.goNext()) return false;
      event.preventDefault();
      return true;
    }
    if (event.key === "Enter") { event.preventDefault(); this.acceptActive(); return true; }
    if (event.key === "Escape") { event.preventDefault(); this.rejectActive(); return true; }
    const object = objectByCode.get(event.code);
    if (object && !event.shiftKey) { event.preventDefault(); this.acceptActive([object.id]); return true; }
    return false;
  }

  // Mark a text segment that a suggestion covers.
  decorate(el, part) {
    const item = part.mentions.find((m) => m.suggestion);
    if (!item) return;
    el.classList.add("suggestion");
    el.dataset.suggestion = item.key;
    el.style.setProperty("--suggestion-colour", this.objects.get(item.objects[0])?.colour || "#666");
    if (item.key === this.active) el.classList.add("suggestion-active");
    if (item.key === this.next) el.classList.add("suggestion-next");
    const names = item.objects.map((id) => this.objects.get(id)?.label).join(" + ");
    el.title = `Suggested: ${names}`;
  }

  // The segments' pseudo-mentions of utterance: no objects, so nothing counts them.
  pseudoMentions(utteranceId, mentions, readOnly) {
    return this.visible(mentions, readOnly)
      .filter((s) => s.utterance === utteranceId)
      .map((s) => ({ ...s, objects: [], suggestion: true, id: `suggestion-${s.key}` }));
  }

  // "“the box” → Box": what a suggestion links, in words.
  describe(item) {
    return `“${item.text}” → ${item.objects.map((id) => this.objects.get(id)?.label).join(" + ")}`;
  }

  renderBar(mentions, readOnly) {
    if (!this.bar) return;
    const item = this.activeItem(mentions, readOnly);
    const next = item ? null : this.nextItem(mentions, readOnly);
    if (!item && !next) { this.bar.hidden = true; this.bar.replaceChildren(); return; }
    const label = document.createElement("span");
    label.className = "suggestion-label";
    if (item) {
      const why = item.source === "yours" ? "as you linked it before" : `from the object's ${item.source}`;
      label.textContent = `Suggested: ${this.describe(item)} (${why}).`;
      const accept = button(`Accept (Enter)`, { suggestionAccept: "" }, "primary");
      const reject = button("Reject (Esc)", { suggestionReject: "" });
      this.bar.replaceChildren(label, accept, reject);
    } else {
      label.textContent = `Next suggestion: ${this.describe(next)}.`;
      this.bar.replaceChildren(label, button("Go to it (Enter)", { suggestionGo: "" }));
    }
    label.title = label.textContent;
    this.bar.hidden = false;
  }
}

function button(text, dataset, className = "") {
  const el = document.createElement("button");
  el.type = "button";
  el.textContent = text;
  if (className) el.className = className;
  Object.assign(el.dataset, dataset);
  return el;
}
