// Refresh the survey dashboard's counts every ten seconds without reloading the page.

const box = document.querySelector("[data-dashboard]");
async function refresh() {
  try {
    const response = await fetch(box.dataset.url, { credentials: "same-origin" });
    if (response.ok) box.innerHTML = await response.text();
  } catch {
    // A failed refresh keeps the last counts; the next tick tries again.
  }
}
window.setInterval(refresh, 10000);
