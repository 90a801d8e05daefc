// Keep a run from being started twice by a double click while the evaluation runs, and show
// the choice of other studies only when the run trains on them.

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

for (const form of document.querySelectorAll("form#run-form")) {
  const studies = form.querySelector("[data-train-studies]");
  const radios = form.querySelectorAll("[data-train-on] input[type=radio]");
  if (!studies || !radios.length) continue;
  const update = () => {
    const checked = form.querySelector("[data-train-on] input[type=radio]:checked");
    // Kept visible while it shows an error, so the message is not hidden with the field.
    const hasError = studies.querySelector(".error-box") !== null;
    studies.hidden = !hasError && (!checked || checked.value === "this");
  };
  for (const radio of radios) radio.addEventListener("change", update);
  update();
}
