// Mention list under each utterance, the selected mention's note and unsure flag, and the
// label tip of an underline: every mention is reachable by keyboard, even one hidden under another.

const tip = document.getElementById("mention-tip");
const editor = document.getElementById("mention-editor");
const noteInput = document.getElementById("note-input");
const unsureInput = document.getElementById("unsure-input");

// "“the tube” → Tube, Box · topic · unsure": what a mention is, in words.
export function describe(mention, objects) {
  const labels = mention.objects.map((id) => objects.get(id)?.label || "?").join(", ");
  const flags = [mention.is_topic && "topic", mention.is_unsure && "unsure", mention.note && "note"];
  return [`“${mention.text}” → ${labels}`, ...flags.filter(Boolean)].join(" · ");
}

// Show the tip under anchor, one line per mention (innermost first), or hide it.
export function showTip(anchor, mentions, objects) {
  if (!anchor?.isConnected || !mentions.length) { tip.hidden = true; return; }
  tip.replaceChildren(...mentions.map((m) => Object.assign(document.createElement("div"), { textContent: describe(m, objects) })));
  tip.hidden = false;
  const box = anchor.getBoundingClientRect();
  const area = tip.parentElement.getBoundingClientRect();
  tip.style.left = `${box.left - area.left}px`;
  tip.style.top = `${box.bottom - area.top + 4}px`;
}

function item(mention, objects, selected) {
  const li = document.createElement("li");
  const button = document.createElement("button");
  button.type = "button";
  button.className = "mention-item";
  button.dataset.mention = String(mention.id);
  button.setAttribute("aria-pressed", String(mention.id === selected));
  const colour = objects.get(mention.objects[0])?.colour;
  if (colour) button.style.setProperty("--object-colour", colour);
  button.textContent = describe(mention, objects);
  li.append(button);
  return li;
}

// Wire the lists and the editor; returns render(state), to call whenever the mentions change.
export function setupMentionList({ objects, onSelect, onChange, onHover }) {
  const lists = [...document.querySelectorAll(".mention-list")];
  const anchorOf = (id) => document.querySelector(`.utterance-text .mention[data-mentions~="${CSS.escape(id)}"]`);
  let current = null;
  let readOnly = false;
  for (const list of lists) {
    list.addEventListener("click", (event) => {
      const button = event.target.closest(".mention-item");
      // Selecting rebuilds the list; the text's own click handler must not see a detached item.
      event.stopPropagation();
      if (button) onSelect(button.dataset.mention);
    });
    list.addEventListener("focusin", (event) => {
      const id = event.target.closest(".mention-item")?.dataset.mention;
      if (id) onHover(id, () => anchorOf(id));
    });
    list.addEventListener("focusout", () => onHover(null));
    list.addEventListener("mouseover", (event) => {
      const id = event.target.closest(".mention-item")?.dataset.mention;
      if (id) onHover(id, () => anchorOf(id));
    });
    list.addEventListener("mouseleave", () => onHover(null));
  }
  const saveNote = () => {
    if (current && !readOnly && noteInput.value !== (current.note || "")) onChange(current, { note: noteInput.value });
  };
  noteInput.addEventListener("change", saveNote);
  // A note typed just before leaving the page still goes into the save queue (kept offline too).
  window.addEventListener("pagehide", saveNote);
  noteInput.addEventListener("keydown", (event) => {
    if (event.key !== "Enter" && event.key !== "Escape") return;
    event.preventDefault();
    if (event.key === "Escape") noteInput.value = current?.note || "";
    else saveNote();
    document.querySelector(`.mention-item[data-mention="${CSS.escape(String(current?.id))}"]`)?.focus();
  });
  unsureInput.addEventListener("change", () => {
    if (current && !readOnly) onChange(current, { is_unsure: unsureInput.checked });
  });

  return function render(state) {
    // Rebuilding a list must not drop the keyboard's place in it.
    const focused = document.activeElement?.closest?.(".mention-item");
    const focusedList = focused?.closest(".mention-list");
    for (const list of lists) {
      const id = Number(list.dataset.utterance);
      const own = state.mentions.filter((m) => m.utterance === id).sort((a, b) => a.start - b.start || b.end - a.end);
      list.replaceChildren(...own.map((m) => item(m, objects, state.selected)));
      list.hidden = !own.length;
    }
    if (focused) {
      const again = [focused.dataset.mention, String(state.selected)]
        .map((id) => focusedList.querySelector(`.mention-item[data-mention="${CSS.escape(id)}"]`))
        .find(Boolean);
      (again || focusedList.previousElementSibling).focus();
    }
    const mention = state.mentions.find((m) => m.id === state.selected) || null;
    readOnly = state.readOnly;
    current = mention;
    if (!mention) { editor.hidden = true; return; }
    editor.querySelector("#editor-title").textContent = describe(mention, objects);
    if (document.activeElement !== noteInput) noteInput.value = mention.note || "";
    unsureInput.checked = Boolean(mention.is_unsure);
    noteInput.disabled = unsureInput.disabled = state.readOnly;
    editor.hidden = false;
  };
}

// Put the cursor in the selected mention's note field.
export function focusNote() {
  if (!editor.hidden && !noteInput.disabled) noteInput.focus();
}
