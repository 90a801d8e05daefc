// Drop many files at once: match them to the page's utterances, monologues or new distractor
// scenes, show the match to confirm, then upload them one by one with progress, without a reload.
// Each file goes through the page's own single-file action, so it is checked the same way.

import { matchFiles, monologueTargets, naturalCompare, stemOf, unmatchedTargets, utteranceTargets } from "./file-match.js";
import { postFormWithProgress } from "../common/form-post.js";

function pageMonologues() {
  return [...document.querySelectorAll("li[data-monologue]")].map((item) => ({
    id: item.dataset.item,
    slug: item.dataset.monologue,
    utterances: [...item.querySelectorAll("li[data-utterance]")].map((u) => ({ id: u.dataset.item })),
  }));
}

// What each kind of file becomes: its targets, the action it is posted to and its field.
const KINDS = {
  utterance: { targets: () => utteranceTargets(pageMonologues()), action: "audio-upload", key: "utterance", field: "audio" },
  monologue: { targets: () => monologueTargets(pageMonologues()), action: "recording-upload", key: "monologue", field: "recording" },
  distractor: { targets: null, action: "distractor-add", key: null, field: "image" },
};

function megabytes(bytes) {
  return `${(bytes / 2 ** 20).toFixed(bytes < 2 ** 20 ? 2 : 1)} MB`;
}

function cell(row, text, className = "") {
  const td = document.createElement("td");
  td.textContent = text;
  if (className) td.className = className;
  row.append(td);
  return td;
}

function setUp(box, hooks) {
  const input = box.querySelector("[data-bulk-files]");
  const zone = box.querySelector("[data-drop-zone]");
  const review = box.querySelector("[data-bulk-review]");
  const body = box.querySelector("[data-bulk-rows]");
  const missing = box.querySelector("[data-bulk-missing]");
  const start = box.querySelector("[data-bulk-start]");
  const clear = box.querySelector("[data-bulk-clear]");
  const summary = box.querySelector("[data-bulk-summary]");
  let rows = [];
  let busy = false;

  function kind() {
    const checked = box.querySelector("input[name=bulk-kind]:checked");
    return checked ? checked.value : box.dataset.bulk;
  }

  function limit() {
    const checked = box.querySelector("input[name=bulk-kind]:checked");
    return Number(checked ? checked.dataset.maxBytes : box.dataset.maxBytes);
  }

  function matchAll(files) {
    const config = KINDS[kind()];
    if (!config.targets) {
      const sorted = [...files].sort((a, b) => naturalCompare(a.name, b.name));
      return { rows: sorted.map((file) => ({ file, target: { id: null, label: `new scene “${stemOf(file.name)}”` }, how: "file", problem: "" })), left: [] };
    }
    const targets = config.targets();
    const matched = matchFiles(files, targets);
    return { rows: matched, left: unmatchedTargets(matched, targets) };
  }

  function show(files) {
    if (busy) return;
    const result = matchAll(files);
    rows = result.rows.map((row) => {
      const most = limit();
      const problem = row.target && row.file.size > most ? `${row.file.name}: the file is larger than ${Math.floor(most / 2 ** 20)} MB` : "";
      return problem ? { ...row, target: null, problem } : row;
    });
    body.replaceChildren();
    for (const row of rows) {
      const tr = document.createElement("tr");
      tr.dataset.bulkRow = row.file.name;
      cell(tr, row.file.name);
      cell(tr, megabytes(row.file.size));
      if (row.target) {
        cell(tr, row.how === "order" ? `${row.target.label} (by order)` : row.target.label);
        row.status = cell(tr, "ready", "muted");
      } else {
        cell(tr, "not matched", "bad");
        row.status = cell(tr, `Not uploaded: ${row.problem}.`, "bad");
      }
      row.status.dataset.bulkStatus = "";
      body.append(tr);
    }
    const ready = rows.filter((row) => row.target).length;
    summary.textContent = `${rows.length} file${rows.length === 1 ? "" : "s"}, ${ready} matched. Nothing is stored until you upload.`;
    missing.textContent = result.left.length ? `Without a file: ${result.left.map((t) => t.label).join(", ")}.` : "";
    start.textContent = `Upload ${ready} file${ready === 1 ? "" : "s"}`;
    start.disabled = ready === 0;
    review.hidden = false;
    hooks.say(summary.textContent);
  }

  async function uploadAll() {
    const config = KINDS[kind()];
    busy = true;
    start.disabled = true;
    clear.disabled = true;
    let stored = 0;
    let refused = 0;
    for (const row of rows.filter((r) => r.target)) {
      const progress = document.createElement("progress");
      progress.max = 1;
      progress.value = 0;
      progress.setAttribute("aria-label", `Upload of ${row.file.name}`);
      row.status.className = "";
      row.status.replaceChildren(progress);
      const fields = { action: config.action };
      if (config.key) fields[config.key] = row.target.id;
      const answer = await postFormWithProgress(
        fields,
        { name: config.field, blob: row.file, filename: row.file.name },
        (fraction) => {
          progress.value = fraction;
        },
      );
      row.status.className = answer.ok ? "ok" : "bad";
      row.status.textContent = answer.ok ? answer.message : `Refused: ${answer.error || "not saved"}`;
      if (answer.ok) {
        stored += 1;
        hooks.stored?.(kind(), row.target, answer);
      } else {
        refused += 1;
      }
    }
    busy = false;
    clear.disabled = false;
    const text = `${stored} file${stored === 1 ? "" : "s"} stored${refused ? `, ${refused} refused (see the table)` : ""}.`;
    summary.textContent = text;
    hooks.say(text);
  }

  input.addEventListener("change", () => show([...input.files]));
  zone.addEventListener("dragover", (event) => {
    if (![...event.dataTransfer.types].includes("Files")) return;
    event.preventDefault();
    zone.classList.add("over");
  });
  zone.addEventListener("dragleave", () => zone.classList.remove("over"));
  zone.addEventListener("drop", (event) => {
    if (!event.dataTransfer.files.length) return;
    event.preventDefault();
    zone.classList.remove("over");
    show([...event.dataTransfer.files]);
  });
  box.querySelectorAll("input[name=bulk-kind]").forEach((radio) => {
    radio.addEventListener("change", () => {
      if (rows.length) show(rows.map((row) => row.file));
    });
  });
  start.addEventListener("click", uploadAll);
  clear.addEventListener("click", () => {
    rows = [];
    input.value = "";
    body.replaceChildren();
    review.hidden = true;
  });
}

export function setUpBulkUploads(hooks) {
  document.querySelectorAll("[data-bulk]").forEach((box) => {
    box.hidden = false;
    setUp(box, hooks);
  });
}
