// Live preview of a study's Markdown texts, rendered by the server's one renderer.

import { csrfToken } from "../common/http.js";

const DELAY_MS = 300;

const form = document.querySelector("[data-markdown-preview]");
const url = form?.dataset.markdownPreview;

function watch(textarea, target) {
  let timer = null;
  let sent = 0;
  async function refresh() {
    const ticket = ++sent;
    const body = new FormData();
    body.append("csrfmiddlewaretoken", csrfToken());
    body.append("text", textarea.value);
    target.setAttribute("aria-busy", "true");
    try {
      const response = await fetch(url, { method: "POST", body, credentials: "same-origin" });
      const data = await response.json();
      // An older answer arriving after a newer one must not overwrite it.
      if (ticket !== sent) return;
      if (response.ok) {
        // The server escaped every character typed: this HTML holds only Markdown's own tags.
        target.innerHTML = data.html;
      } else {
        target.textContent = (data.problems || ["The preview could not be rendered."]).join(" ");
      }
    } catch {
      if (ticket === sent) target.textContent = "The preview could not be reached; the text is not lost.";
    } finally {
      if (ticket === sent) target.removeAttribute("aria-busy");
    }
  }
  textarea.addEventListener("input", () => {
    clearTimeout(timer);
    timer = setTimeout(refresh, DELAY_MS);
  });
}

if (form && url) {
  for (const target of form.querySelectorAll("[data-preview-for]")) {
    const textarea = document.getElementById(target.dataset.previewFor);
    if (textarea) watch(textarea, target);
  }
}
