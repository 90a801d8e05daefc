// The one way the pages talk to the server: the CSRF token, JSON requests, and one serial send
// queue with one retry policy (form-post.js posts a builder form's fields with this token).

export function csrfToken() {
  const input = document.querySelector("input[name=csrfmiddlewaretoken]");
  return input ? input.value : "";
}

// Send body as JSON (or no body) with the CSRF token; resolves to the Response, rejects offline.
export function sendJson(url, { method = "POST", body, keepalive = false } = {}) {
  const headers = { "X-CSRFToken": csrfToken(), Accept: "application/json" };
  if (body !== undefined) headers["Content-Type"] = "application/json";
  return fetch(url, {
    method,
    headers,
    body: body === undefined ? undefined : JSON.stringify(body),
    credentials: "same-origin",
    keepalive,
  });
}

// The retry policy: no answer, a server error or "too many requests" is tried again after a
// wait that grows; any other answer, a refusal included, is final and says why.
export const RETRY_MS = [1000, 2000, 5000, 10000, 20000];
export const shouldRetry = (response) => !response || response.status >= 500 || response.status === 429;
export const retryDelay = (failures) => RETRY_MS[Math.min(failures, RETRY_MS.length) - 1];

// Items sent one at a time, in the order pushed (two in flight could be stored in the other
// order), each until the server answers it. With a storageKey the items waiting outlive a
// reload or a closed tab. push() resolves once its item has been tried: answered, or failed
// and waiting for its next try.
export class SendQueue {
  // send(item) -> Promise<Response>; answered(item, response) is awaited before the next item;
  // onStatus(pending, failures) after every change.
  constructor({ send, answered, onStatus = () => {}, storageKey = null }) {
    this.send = send;
    this.answered = answered;
    this.onStatus = onStatus;
    this.storageKey = storageKey;
    this.items = this.load();
    this.busy = false;
    this.failures = 0;
    this.timer = null;
    this.tried = new Map();
    window.addEventListener("online", () => this.retryNow());
  }

  load() {
    if (!this.storageKey) return [];
    try {
      return JSON.parse(localStorage.getItem(this.storageKey) || "[]");
    } catch {
      return [];
    }
  }

  persist() {
    if (!this.storageKey) return;
    try {
      if (this.items.length) localStorage.setItem(this.storageKey, JSON.stringify(this.items));
      else localStorage.removeItem(this.storageKey);
    } catch {
      // Storage may be full or disabled; the queue still lives in memory.
    }
  }

  get pending() {
    return this.items.length;
  }

  push(item) {
    this.items.push(item);
    this.persist();
    const tried = new Promise((resolve) => this.tried.set(item, resolve));
    this.run();
    return tried;
  }

  settle(item) {
    this.tried.get(item)?.();
    this.tried.delete(item);
  }

  retryNow() {
    window.clearTimeout(this.timer);
    this.timer = null;
    return this.run();
  }

  async run() {
    if (this.busy || this.timer) return;
    this.busy = true;
    try {
      while (this.items.length) {
        this.onStatus(this.items.length, this.failures);
        const item = this.items[0];
        let response = null;
        try {
          response = await this.send(item);
        } catch {
          response = null;
        }
        if (shouldRetry(response)) {
          this.failures += 1;
          this.onStatus(this.items.length, this.failures);
          this.settle(item);
          this.timer = window.setTimeout(() => {
            this.timer = null;
            this.run();
          }, retryDelay(this.failures));
          return;
        }
        this.failures = 0;
        this.items.shift();
        this.persist();
        await this.answered(item, response);
        this.settle(item);
      }
      this.onStatus(0, 0);
    } finally {
      this.busy = false;
    }
  }
}
