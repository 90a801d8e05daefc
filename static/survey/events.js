// Send participant events (audio, clicks) to the server in small batches, one request at a time.

import { SendQueue, sendJson } from "../common/http.js";

// The server takes at most this many events per request.
const MAX_BATCH = 100;

export class EventLog {
  // With immediate, every event is sent as it happens (a click is an answer being given).
  constructor(url, { immediate = false } = {}) {
    this.url = url;
    this.immediate = immediate;
    this.waiting = [];
    this.timer = null;
    this.lastBatch = Promise.resolve();
    // The server keeps events in the order it receives them, so a batch waits for the last;
    // one that gets no answer or a server error is sent again, a refusal (4xx) is final.
    this.batches = new SendQueue({
      send: (events) => sendJson(this.url, { body: { events }, keepalive: true }),
      answered: () => {},
    });
    // Leaving the page must not drop the last events (ended, hidden): send them at once.
    window.addEventListener("pagehide", () => this.flush({ now: true }));
  }

  add(kind, fields = {}) {
    this.waiting.push({ kind, t: Math.round(performance.now()), ...fields });
    if (this.immediate && !this.timer) {
      // What one click logs (an unselect and a select) leaves together, at the end of the click.
      this.timer = window.setTimeout(() => this.flush(), 0);
    } else if (this.waiting.length >= 20) {
      this.flush();
    } else if (!this.timer) {
      this.timer = window.setTimeout(() => this.flush(), 1000);
    }
  }

  // Hand the waiting events to the queue in batches; resolves once the last batch has been
  // tried. With now (the page is being left) they go out at once, beside a request in flight.
  flush({ now = false } = {}) {
    window.clearTimeout(this.timer);
    this.timer = null;
    if (!this.url) return Promise.resolve();
    const batches = [];
    while (this.waiting.length) batches.push(this.waiting.splice(0, MAX_BATCH));
    if (now) {
      for (const events of batches) sendJson(this.url, { body: { events }, keepalive: true }).catch(() => {});
      return Promise.resolve();
    }
    for (const events of batches) this.lastBatch = this.batches.push(events);
    return this.lastBatch;
  }
}
