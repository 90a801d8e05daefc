// Saving queue of the annotation page: sends changes in order, keeps them while offline.

const RETRY_MS = [1000, 2000, 5000, 10000, 20000];

export class SaveQueue {
  constructor({ storageKey, csrfToken, onStatus, onDone, onRejected }) {
    this.storageKey = storageKey;
    this.csrfToken = csrfToken;
    this.onStatus = onStatus;
    this.onDone = onDone;
    this.onRejected = onRejected;
    this.ops = this.load();
    this.busy = false;
    this.failures = 0;
    this.ids = new Map();
    window.addEventListener("online", () => this.run());
  }

  load() {
    try {
      return JSON.parse(localStorage.getItem(this.storageKey) || "[]");
    } catch {
      return [];
    }
  }

  persist() {
    // A reload or a closed tab while offline must not lose what was queued.
    try {
      if (this.ops.length) localStorage.setItem(this.storageKey, JSON.stringify(this.ops));
      else localStorage.removeItem(this.storageKey);
    } catch {
      // Storage may be full or disabled; the queue still lives in memory.
    }
  }

  push(op) {
    this.ops.push(op);
    this.persist();
    this.run();
  }

  get pending() {
    return this.ops.length;
  }

  // Map a client-side id of a mention still being created to the id the server gave it.
  resolve(id) {
    return this.ids.get(id) ?? id;
  }

  status() {
    if (!this.ops.length) this.onStatus("saved", "Saved");
    else if (this.failures) this.onStatus("offline", `Offline — ${this.ops.length} change(s) waiting`);
    else this.onStatus("saving", "Saving…");
  }

  async run() {
    if (this.busy) return;
    this.busy = true;
    try {
      while (this.ops.length) {
        this.status();
        const op = this.ops[0];
        let response;
        try {
          response = await fetch(op.url.replace("{id}", String(this.resolve(op.id))), {
            method: op.method,
            credentials: "same-origin",
            headers: { "Content-Type": "application/json", "X-CSRFToken": this.csrfToken, Accept: "application/json" },
            body: op.body ? JSON.stringify(op.body) : undefined,
          });
        } catch {
          response = null;
        }
        if (!response || response.status >= 500 || response.status === 429) {
          this.failures += 1;
          this.status();
          const wait = RETRY_MS[Math.min(this.failures - 1, RETRY_MS.length - 1)];
          this.busy = false;
          setTimeout(() => this.run(), wait);
          return;
        }
        this.failures = 0;
        const payload = response.status === 204 ? null : await response.json().catch(() => null);
        this.ops.shift();
        this.persist();
        if (response.ok) {
          if (op.kind === "create" && payload?.mention) this.ids.set(op.localId, payload.mention.id);
          this.onDone(op, payload);
        } else {
          // A field's refusal ({"note": ["…"]}) is as clear as a detail, so it is shown as one.
          const field = Object.values(payload || {}).flat().find((value) => typeof value === "string");
          this.onRejected(op, payload?.detail || field || `The server refused the change (${response.status}).`);
        }
      }
      this.status();
    } finally {
      this.busy = false;
    }
  }
}
