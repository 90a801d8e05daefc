// Add an object on the objects page in place: the slug follows the label, errors show in the form.

import { postForm } from "../common/form-post.js";

const form = document.querySelector("[data-object-add]");
const list = document.querySelector("[data-testid=object-list]");
const problemBox = form.querySelector("[data-testid=object-add-problems]");
const statusLine = form.querySelector("[data-testid=object-add-status]");
const field = (name) => form.elements.namedItem(name);

// What the server's slug rule accepts: lower-case letters and digits, single - between them.
function slugFrom(label) {
  return label.normalize("NFKD").replace(/[\u0300-\u036f]/g, "").toLowerCase()
    .replace(/[^a-z0-9]+/g, "-").replace(/^-+|-+$/g, "");
}

// The slug follows the label until it is typed in; emptied, it follows again.
let slugTyped = false;
field("label").addEventListener("input", () => {
  if (!slugTyped) field("slug").value = slugFrom(field("label").value);
});
field("slug").addEventListener("input", () => {
  slugTyped = field("slug").value !== "";
});
form.querySelector("[data-slug-follows]").hidden = false;

function showProblems(problems) {
  problemBox.querySelector("ul").replaceChildren(...problems.map((text) => {
    const item = document.createElement("li");
    item.textContent = text;
    return item;
  }));
  problemBox.hidden = !problems.length;
}

function appendRow(html) {
  const template = document.createElement("template");
  template.innerHTML = html.trim();
  const row = template.content.firstElementChild;
  list.querySelector("[data-no-objects]")?.remove();
  // The row that was last can now move down.
  const last = list.querySelector("[data-object-row]:last-of-type button[value=down]");
  if (last) last.disabled = false;
  list.append(row);
  return row;
}

form.addEventListener("submit", async (event) => {
  event.preventDefault();
  const button = field("action");
  button.disabled = true;
  statusLine.textContent = "Adding…";
  const fields = Object.fromEntries(new FormData(form));
  delete fields.csrfmiddlewaretoken;
  const answer = await postForm(fields, null, form.dataset.objectAdd);
  button.disabled = false;
  if (!answer.ok) {
    showProblems(answer.problems?.length ? answer.problems : [answer.error]);
    statusLine.textContent = "";
    return;
  }
  showProblems([]);
  appendRow(answer.row);
  document.dispatchEvent(new CustomEvent("object-added", { detail: answer.object }));
  for (const name of ["label", "slug", "aliases"]) field(name).value = "";
  field("colour").value = answer.colour;
  slugTyped = false;
  statusLine.textContent = answer.message;
  field("label").focus();
});
