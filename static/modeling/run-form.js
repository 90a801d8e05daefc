// Keep a run from being started twice by a double click while the evaluation runs.

for (const form of document.querySelectorAll("form[data-busy-label]")) {
  form.addEventListener("submit", () => {
    const button = form.querySelector("button[type=submit]");
    if (!button) return;
    // Disabled after this tick, so the browser still sends the submission.
    setTimeout(() => {
      button.disabled = true;
      button.textContent = form.dataset.busyLabel;
    }, 0);
  });
}
