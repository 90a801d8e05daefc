// The mapping page of a cue import: a value whose tiers are all ignored needs no object, so
// its row is dimmed while they are.

const form = document.getElementById("cue-mapping");

function tierChoices() {
  const chosen = new Map();
  for (const row of form.querySelectorAll("tr[data-tier]")) {
    chosen.set(row.dataset.tier, row.querySelector("select").value);
  }
  return chosen;
}

function refresh() {
  const chosen = tierChoices();
  for (const row of form.querySelectorAll("tr[data-value]")) {
    const tiers = row.dataset.tiers.split(" ");
    const used = tiers.some((name) => chosen.get(name) !== "ignore");
    row.classList.toggle("unused", !used);
  }
}

if (form) {
  form.addEventListener("change", (event) => {
    if (event.target.closest("tr[data-tier]")) refresh();
  });
  refresh();
}
