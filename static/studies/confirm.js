// Ask before a form that deletes something is sent.

export function confirmDeletions(root = document) {
  root.addEventListener("submit", (event) => {
    const form = event.target.closest("form[data-confirm]");
    if (form && !window.confirm(form.dataset.confirm)) event.preventDefault();
  });
}

confirmDeletions();
