// Saving queue of the annotation page: sends changes in order, keeps them while offline.

import { SendQueue, sendJson } from "../common/http.js";

export class SaveQueue extends SendQueue {
  constructor({ storageKey, onStatus, onDone, onRejected }) {
    super({
      storageKey,
      send: (op) => sendJson(op.url.replace("{id}", String(this.resolve(op.id))), { method: op.method, body: op.body }),
      answered: (op, response) => this.answer(op, response),
      onStatus: (pending, failures) => {
        if (!pending) onStatus("saved", "Saved");
        else if (failures) onStatus("offline", `Offline — ${pending} change(s) waiting`);
        else onStatus("saving", "Saving…");
      },
    });
    this.onDone = onDone;
    this.onRejected = onRejected;
    this.ids = new Map();
  }

  // Map a client-side id of a mention still being created to the id the server gave it.
  resolve(id) {
    return this.ids.get(id) ?? id;
  }

  async answer(op, response) {
    const payload = response.status === 204 ? null : await response.json().catch(() => null);
    if (response.ok) {
      const created = payload?.mention || payload?.cue;
      if (op.kind === "create" && created) this.ids.set(op.localId, created.id);
      this.onDone(op, payload);
    } else {
      // A field's refusal ({"note": ["…"]}) is as clear as a detail, so it is shown as one.
      const field = Object.values(payload || {}).flat().find((value) => typeof value === "string");
      this.onRejected(op, payload?.detail || field || `The server refused the change (${response.status}).`);
    }
  }
}
