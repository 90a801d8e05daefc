// Send a builder form's fields (plus extra ones) to its page, or to url, and read the JSON answer.

export function csrfToken() {
  const input = document.querySelector("input[name=csrfmiddlewaretoken]");
  return input ? input.value : "";
}

export async function postForm(fields, file = null, url = window.location.pathname) {
  const body = new FormData();
  body.append("csrfmiddlewaretoken", csrfToken());
  for (const [name, value] of Object.entries(fields)) body.append(name, value);
  if (file) body.append(file.name, file.blob, file.filename);
  let response;
  try {
    response = await fetch(url, {
      method: "POST",
      body,
      headers: { Accept: "application/json" },
      credentials: "same-origin",
    });
  } catch {
    return { ok: false, error: "The server could not be reached; nothing was saved." };
  }
  let data = {};
  try {
    data = await response.json();
  } catch {
    data = { error: `The server answered ${response.status}; nothing was saved.` };
  }
  return { ok: response.ok && data.ok === true, ...data };
}
