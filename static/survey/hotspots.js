// Answer Q1 (one object, radios) or Q2 (any objects, checkboxes) on the scene's SVG hotspots.

import { EventLog } from "./events.js";

const form = document.querySelector("[data-answer]");
const question = form.dataset.question;
const multiple = form.dataset.multiple === "true";
const regions = Array.from(form.querySelectorAll(".hotspot"));
const inputs = form.querySelector("[data-inputs]");
const selection = form.querySelector("[data-selection]");
const submit = form.querySelector("[data-submit]");
const none = form.querySelector("[data-none]");
// Each click is stored as it is given, so a reload shows the choice (the server renders it).
const log = new EventLog(form.dataset.eventsUrl, { immediate: true });
const overlay = form.querySelector(".scene-overlay");
const targets = Array.from(form.querySelectorAll(".hotspot-target"));
const regionOf = new Map(regions.map((region) => [region.dataset.object, region]));
// A finger needs about this many CSS px (WCAG 2.5.8 asks for 24); smaller regions get an
// invisible circle this wide under them, so a tap on or near them still lands.
const TARGET_PX = 28;

function chosen() {
  return regions.filter((region) => region.getAttribute("aria-checked") === "true");
}

function render() {
  const picked = chosen();
  inputs.replaceChildren(
    ...picked.map((region) => {
      const input = document.createElement("input");
      input.type = "hidden";
      input.name = "object";
      input.value = region.dataset.object;
      return input;
    }),
  );
  const labels = picked.map((region) => region.getAttribute("aria-label"));
  if (none && none.checked) {
    selection.textContent = "Chosen: none of these.";
  } else {
    selection.textContent = labels.length ? `Chosen: ${labels.join(", ")}.` : "Nothing chosen yet.";
  }
  submit.disabled = !(picked.length > 0 || (none && none.checked));
}

function setChecked(region, checked) {
  if ((region.getAttribute("aria-checked") === "true") === checked) return;
  region.setAttribute("aria-checked", String(checked));
  region.classList.toggle("selected", checked);
  log.add(checked ? "select" : "unselect", { question, object: region.dataset.object });
}

function toggle(region) {
  if (none && none.checked) {
    none.checked = false;
    log.add("none-off", { question });
  }
  if (multiple) {
    setChecked(region, region.getAttribute("aria-checked") !== "true");
  } else {
    for (const other of regions) {
      if (other !== region) setChecked(other, false);
      other.tabIndex = other === region ? 0 : -1;
    }
    setChecked(region, true);
  }
  render();
}

for (const region of regions) {
  region.addEventListener("click", () => {
    toggle(region);
    region.focus();
  });
  region.addEventListener("keydown", (event) => {
    if (event.key === " " || event.key === "Enter") {
      event.preventDefault();
      toggle(region);
    } else if (!multiple && ["ArrowRight", "ArrowDown", "ArrowLeft", "ArrowUp"].includes(event.key)) {
      // A radio group moves and selects with the arrow keys.
      event.preventDefault();
      const step = event.key === "ArrowRight" || event.key === "ArrowDown" ? 1 : -1;
      const next = regions[(regions.indexOf(region) + step + regions.length) % regions.length];
      toggle(next);
      next.focus();
    }
  });
}

function sizeTargets() {
  const box = overlay.getBoundingClientRect();
  const view = overlay.viewBox.baseVal;
  if (!box.width || !view || !view.width) return;
  // The overlay stretches the scene's own pixels; a circle must be wide enough both ways.
  const scale = Math.min(box.width / view.width, box.height / view.height);
  for (const target of targets) {
    const region = regionOf.get(target.dataset.targetFor);
    const bounds = region.getBBox();
    const small = Math.min(bounds.width, bounds.height) * scale < TARGET_PX;
    target.setAttribute("r", small ? String(TARGET_PX / 2 / scale) : "0");
  }
}

for (const target of targets) {
  target.addEventListener("click", () => {
    const region = regionOf.get(target.dataset.targetFor);
    toggle(region);
    region.focus();
  });
}
sizeTargets();
new ResizeObserver(sizeTargets).observe(overlay);

if (none) {
  none.addEventListener("change", () => {
    if (none.checked) {
      for (const region of regions) setChecked(region, false);
    }
    log.add(none.checked ? "none" : "none-off", { question });
    render();
  });
}

form.addEventListener("submit", () => log.flush());
render();
