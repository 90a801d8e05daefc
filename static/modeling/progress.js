// Follow a queued or running model run or plan: poll its status endpoint, move the progress
// bar, and reload once it is finished or failed, when the server shows the report or the reason.

const POLL_MS = 1000;
const MAX_POLL_MS = 10000;

function show(section, status) {
  const label = section.querySelector("[data-status-label]");
  const text = section.querySelector("[data-progress-text]");
  const bar = section.querySelector("[data-progress-bar]");
  const hint = section.querySelector("[data-hint]");
  label.textContent = status.label;
  text.textContent = status.progress;
  if (status.total > 0) {
    bar.max = status.total;
    bar.value = status.done;
  } else {
    bar.removeAttribute("value"); // indeterminate until the engine reports a total
  }
  bar.textContent = status.progress;
  hint.textContent = status.hint;
  hint.hidden = !status.hint;
}

function follow(section) {
  const url = section.dataset.statusUrl;
  let wait = POLL_MS;
  const poll = async () => {
    try {
      const response = await fetch(url, {
        headers: { Accept: "application/json" },
        credentials: "same-origin",
        cache: "no-store",
      });
      if (!response.ok) throw new Error(`status ${response.status}`);
      const status = await response.json();
      if (status.status === "finished" || status.status === "failed") {
        window.location.reload();
        return;
      }
      show(section, status);
      wait = POLL_MS;
    } catch {
      // A server restarting or a dropped connection: try again, less often.
      wait = Math.min(wait * 2, MAX_POLL_MS);
    }
    setTimeout(poll, wait);
  };
  setTimeout(poll, wait);
}

for (const section of document.querySelectorAll("[data-status-url]")) follow(section);
