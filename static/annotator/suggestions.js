// Suggestions of the annotation page: dashed underlines of likely mentions, each accepted or
// rejected on its own (never in bulk); one counts only once accepted.

import { mentionFromServer, spanForServer } from "./offsets.js";

export class Suggestions {
  constructor({ data, utterances, objects, csrfToken, mentions, accept, onChange }) {
    this.url = data.api.suggestions;
    this.rejectUrl = data.api.reject;
    this.enabled = Boolean(data.suggestions);
    this.utterances = utterances;
    this.objects = objects;
    this.csrfToken = csrfToken;
    this.mentions = mentions;
    this.accept = accept;
    this.rejected = new Set();
    this.onChange = onChange;
    this.items = [];
    this.active = null;
    this.bar = document.getElementById("suggestion-bar");
    this.timer = null;
    this.bar?.addEventListener("click", (event) => {
      const button = event.target.closest("button");
      if (!button) return;
      if (button.dataset.suggestionAccept !== undefined) this.acceptActive();
      else if (button.dataset.suggestionReject !== undefined) this.rejectActive();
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
      const activeKey = this.active;
      this.items = payload.suggestions.map((s) => {
        const item = mentionFromServer(s, this.utterances.get(s.utterance).text);
        return { ...item, key: `${s.utterance}:${s.start}:${s.end}` };
      }).filter((s) => !this.rejected.has(s.key));
      this.active = this.items.some((s) => s.key === activeKey) ? activeKey : null;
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

  // Make the first suggestion of utterance (or the one after the current) the one keys act on.
  activateFirst(utteranceId, mentions, readOnly) {
    const found = this.visible(mentions, readOnly).find((s) => s.utterance === utteranceId);
    this.active = found ? found.key : null;
    return Boolean(found);
  }

  // Offer the first suggestion after a position (a mention just made), in reading order.
  activateNext(after, mentions, readOnly) {
    const order = [...this.utterances.keys()];
    const u = order.indexOf(after.utterance);
    const next = this.visible(mentions, readOnly)
      .filter((s) => s.key !== after.key)
      .sort((a, b) => order.indexOf(a.utterance) - order.indexOf(b.utterance) || a.start - b.start)
      .find((s) => order.indexOf(s.utterance) > u || (s.utterance === after.utterance && s.start >= after.end));
    this.active = next ? next.key : null;
  }

  acceptActive(objectIds) {
    const item = this.items.find((s) => s.key === this.active);
    if (!item) return;
    this.accept(item, objectIds || item.objects);
    this.activateNext(item, this.mentions(), false);
    this.items = this.items.filter((s) => s !== item);
    this.onChange();
  }

  async rejectActive() {
    const item = this.items.find((s) => s.key === this.active);
    if (!item) return;
    this.activateNext(item, this.mentions(), false);
    this.items = this.items.filter((s) => s !== item);
    this.rejected.add(item.key);
    this.onChange();
    const text = this.utterances.get(item.utterance).text;
    try {
      await fetch(this.rejectUrl, {
        method: "POST",
        credentials: "same-origin",
        headers: { "Content-Type": "application/json", "X-CSRFToken": this.csrfToken, Accept: "application/json" },
        body: JSON.stringify({
          utterance: item.utterance, ...spanForServer(text, item.start, item.end), text: item.text,
        }),
      });
    } catch {
      // Offline: it stays hidden on this page and comes back after a reload, still unaccepted.
    }
  }

  // Keys while a suggestion is active and no words are selected: Enter, a number, Esc.
  onKey(event, objectByCode) {
    if (!this.active) return false;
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
    const names = item.objects.map((id) => this.objects.get(id)?.label).join(" + ");
    el.title = `Suggested: ${names}`;
  }

  // The segments' pseudo-mentions of utterance: no objects, so nothing counts them.
  pseudoMentions(utteranceId, mentions, readOnly) {
    return this.visible(mentions, readOnly)
      .filter((s) => s.utterance === utteranceId)
      .map((s) => ({ ...s, objects: [], suggestion: true, id: `suggestion-${s.key}` }));
  }

  renderBar(mentions, readOnly) {
    if (!this.bar) return;
    const item = this.activeItem(mentions, readOnly);
    if (!item) { this.bar.hidden = true; this.bar.replaceChildren(); return; }
    const label = document.createElement("span");
    const names = item.objects.map((id) => this.objects.get(id)?.label).join(" + ");
    const why = item.source === "yours" ? "as you linked it before" : `from the object's ${item.source}`;
    label.textContent = `Suggested: “${item.text}” → ${names} (${why}).`;
    const accept = button(`Accept (Enter)`, { suggestionAccept: "" }, "primary");
    const reject = button("Reject (Esc)", { suggestionReject: "" });
    const hint = document.createElement("span");
    hint.className = "muted";
    hint.textContent = "Or press another object's number to link it there.";
    this.bar.replaceChildren(label, accept, reject, hint);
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
