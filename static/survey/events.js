// Send participant events (audio, clicks) to the server in small batches, one request at a time.

// The server takes at most this many events per request.
const MAX_BATCH = 100;

function csrfToken() {
  const input = document.querySelector("input[name=csrfmiddlewaretoken]");
  return input ? input.value : "";
}

export class EventLog {
  // With immediate, every event is sent as it happens (a click is an answer being given).
  constructor(url, { immediate = false } = {}) {
    this.url = url;
    this.immediate = immediate;
    this.queue = [];
    this.timer = null;
    this.sending = null;
    this.failures = 0;
    // Leaving the page must not drop the last events (ended, hidden): send them at once.
    window.addEventListener("pagehide", () => this.flush({ now: true }));
  }

  add(kind, fields = {}) {
    this.queue.push({ kind, t: Math.round(performance.now()), ...fields });
    if (this.immediate && !this.timer) {
      // What one click logs (an unselect and a select) leaves together, at the end of the click.
      this.timer = window.setTimeout(() => this.flush(), 0);
    } else if (this.queue.length >= 20) {
      this.flush();
    } else if (!this.timer) {
      this.timer = window.setTimeout(() => this.flush(), 1000);
    }
  }

  flush({ now = false } = {}) {
    window.clearTimeout(this.timer);
    this.timer = null;
    if (!this.queue.length || !this.url) return this.sending || Promise.resolve();
    // The server keeps events in the order it receives them, so a batch waits for the last.
    if (this.sending && !now) return this.sending.then(() => this.flush());
    const events = this.queue.splice(0, MAX_BATCH);
    const request = fetch(this.url, {
      method: "POST",
      headers: { "Content-Type": "application/json", "X-CSRFToken": csrfToken() },
      body: JSON.stringify({ events }),
      credentials: "same-origin",
      keepalive: true,
    })
      .then((response) => {
        // A refusal (4xx) is final and says why; a server or network failure is tried again.
        if (response.status >= 500) throw new Error(`status ${response.status}`);
        this.failures = 0;
      })
      .catch(() => {
        this.queue.unshift(...events);
        this.failures = (this.failures || 0) + 1;
        window.clearTimeout(this.timer);
        const delay = Math.min(30_000, 1000 * 2 ** this.failures);
        this.timer = window.setTimeout(() => this.flush(), delay);
      })
      .finally(() => {
        if (this.sending === request) this.sending = null;
        if (this.queue.length && !this.timer) this.timer = window.setTimeout(() => this.flush(), 0);
      });
    this.sending = request;
    return request;
  }
}
