// Send a builder form's fields (plus extra ones, and a file) to its page, or to url, and read the
// JSON answer.

import { csrfToken } from "./http.js";

function formBody(fields, file) {
  const body = new FormData();
  body.append("csrfmiddlewaretoken", csrfToken());
  for (const [name, value] of Object.entries(fields)) body.append(name, value);
  if (file) body.append(file.name, file.blob, file.filename);
  return body;
}

function answerOf(ok, status, text) {
  let data = {};
  try {
    data = JSON.parse(text);
  } catch {
    data = { error: `The server answered ${status}; nothing was saved.` };
  }
  return { ok: ok && data.ok === true, ...data };
}

export async function postForm(fields, file = null, url = window.location.pathname) {
  let response;
  try {
    response = await fetch(url, {
      method: "POST",
      body: formBody(fields, file),
      headers: { Accept: "application/json" },
      credentials: "same-origin",
    });
  } catch {
    return { ok: false, error: "The server could not be reached; nothing was saved." };
  }
  return answerOf(response.ok, response.status, await response.text());
}

// As postForm, calling onProgress(fraction sent) while the file goes up (fetch cannot tell).
export function postFormWithProgress(fields, file, onProgress, url = window.location.pathname) {
  return new Promise((resolve) => {
    const request = new XMLHttpRequest();
    request.open("POST", url);
    request.setRequestHeader("Accept", "application/json");
    request.upload.addEventListener("progress", (event) => {
      if (event.lengthComputable) onProgress(event.loaded / event.total);
    });
    request.addEventListener("load", () => {
      resolve(answerOf(request.status < 400, request.status, request.responseText));
    });
    request.addEventListener("error", () => {
      resolve({ ok: false, error: "The server could not be reached; nothing was saved." });
    });
    request.send(formBody(fields, file));
  });
}
