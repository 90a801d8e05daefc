// Guidelines side panel: opened from every annotator page by its button or the G key.

export function setupGuidelines() {
  const panel = document.getElementById("guidelines-panel");
  if (!panel) return () => {};
  const toggle = (open = panel.hidden) => {
    panel.hidden = !open;
    document.body.classList.toggle("guidelines-open", open);
  };
  document.querySelectorAll("[data-open-guidelines]").forEach((button) =>
    button.addEventListener("click", () => toggle()));
  panel.querySelectorAll("[data-close-guidelines]").forEach((button) =>
    button.addEventListener("click", () => toggle(false)));
  return toggle;
}

if (!document.getElementById("annotator-data")) {
  const toggle = setupGuidelines();
  document.addEventListener("keydown", (event) => {
    if (event.target.closest("input, textarea, select")) return;
    if (event.key === "g" || event.key === "G") toggle();
  });
}
