// Filter the per-prediction table of a report by monologue, object, utterance, truth and errors.

function rowMatches(row, filters) {
  for (const [name, value] of Object.entries(filters)) {
    if (!value) continue;
    if (name === "wrong") {
      if (!row.dataset.wrong.split(" ").includes(value)) return false;
    } else if (row.dataset[name] !== value) {
      return false;
    }
  }
  return true;
}

function applyFilters(form) {
  const table = document.getElementById(form.dataset.filtersFor);
  const filters = Object.fromEntries(new FormData(form).entries());
  let shown = 0;
  for (const row of table.tBodies[0].rows) {
    const match = rowMatches(row, filters);
    row.hidden = !match;
    if (match) shown += 1;
  }
  const count = form.querySelector("[data-count]");
  if (count) count.textContent = `${shown} of ${table.tBodies[0].rows.length} predictions`;
}

export function start(root = document) {
  for (const form of root.querySelectorAll("form[data-filters-for]")) {
    form.addEventListener("change", () => applyFilters(form));
    form.addEventListener("submit", (event) => event.preventDefault());
    applyFilters(form);
  }
}

start();
