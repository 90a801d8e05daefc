// The rating set-up's button names the run it takes the forms from, as the list changes.

for (const form of document.querySelectorAll("form.rating-forms-take")) {
  const select = form.querySelector("select[name=run]");
  const button = form.querySelector("button[type=submit]");
  select.addEventListener("change", () => {
    button.textContent = `Take forms from run ${select.value}`;
  });
}
