// Send participant events (audio, clicks) to the server in small batches.

function csrfToken() {
  const input = document.querySelector("input[name=csrfmiddlewaretoken]");
  return input ? input.value : "";
}

export class EventLog {
  constructor(url) {
    this.url = url;
    this.queue = [];
    this.timer = null;
    // Leaving the page must not drop the last events (ended, hidden).
    window.addEventListener("pagehide", () => this.flush());
  }

  add(kind, fields = {}) {
    this.queue.push({ kind, t: Math.round(performance.now()), ...fields });
    if (this.queue.length >= 20) {
      this.flush();
    } else if (!this.timer) {
      this.timer = window.setTimeout(() => this.flush(), 1000);
    }
  }

  flush() {
    window.clearTimeout(this.timer);
    this.timer = null;
    if (!this.queue.length || !this.url) return Promise.resolve();
    const events = this.queue.splice(0, this.queue.length);
    return fetch(this.url, {
      method: "POST",
      headers: { "Content-Type": "application/json", "X-CSRFToken": csrfToken() },
      body: JSON.stringify({ events }),
      credentials: "same-origin",
      keepalive: true,
    }).catch(() => undefined);
  }
}
