// Draw and edit the hotspot polygons of a study's objects on its scene; save each finished edit.

import { SendQueue, sendJson } from "../common/http.js";
import {
  clampPoint, contains, fitSize, insertVertex, intersect, midpoint, nearestEdge, parsePoint,
  parsePolygon, percent, rectangle, removeVertex, translate,
} from "./editor-geometry.js";

const SVG_NS = "http://www.w3.org/2000/svg";
const HANDLE_PX = 7; // handle radius on screen, whatever the zoom
const HIT_PX = 8; // how near an edge an Alt/Ctrl-click must be to insert a vertex
const ZOOMS = [1, 1.5, 2, 3, 4, 6, 8];
const FIT_MIN_PX = 200; // the least height the picture gets, however small the window

const root = document.querySelector("[data-hotspot-editor]");
const data = JSON.parse(document.getElementById("editor-data").textContent);
const svg = root.querySelector("[data-testid=editor-canvas]");
const frame = root.querySelector("[data-zoom-frame]");
const scroller = root.querySelector("[data-editor-scroll]");
const stage = root.querySelector(".editor-stage");
const statusLine = root.querySelector("[data-testid=save-status]");
const modeLine = root.querySelector("[data-mode-help]");
const warningList = document.querySelector("[data-testid=hotspot-warnings]");
const q = (id) => root.querySelector(`[data-testid=${id}]`);

// The canvas is drawn in the scene's own pixels (viewBox 0 0 width height), like every scene.
const { width, height } = svg.viewBox.baseVal;
const px = ([x, y]) => [x * width, y * height];

const state = {
  objects: data.objects.map((obj) => ({ ...obj, polygon: obj.polygon.map((p) => [...p]) })),
  selected: null, // index into objects
  vertex: null, // index into the selected polygon
  mode: "select", // select | polygon | rect
  drawing: [], // points placed so far in polygon mode
  box: null, // [start, end] while dragging a rectangle
  drag: null, // { kind: "vertex" | "polygon", start, before }
  zoom: 0,
  fitWidth: 0, // the picture's width on screen at zoom 1, when it fits the window
  undo: [],
  redo: [],
};

const current = () => (state.selected === null ? null : state.objects[state.selected]);

function el(name, attributes = {}) {
  const node = document.createElementNS(SVG_NS, name);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

const pointsAttr = (polygon) => polygon.map((point) => px(point).join(",")).join(" ");

// Size of one screen pixel in viewBox units.
const unitPx = () => width / Math.max(1, svg.getBoundingClientRect().width);

function toImage(event) {
  const box = svg.getBoundingClientRect();
  return clampPoint([(event.clientX - box.left) / box.width, (event.clientY - box.top) / box.height]);
}

function setStatus(text, kind) {
  statusLine.textContent = text;
  statusLine.dataset.state = kind;
}

function render() {
  const unit = unitPx();
  svg.replaceChildren();
  state.objects.forEach((obj, index) => {
    if (obj.polygon.length < 3) return;
    const selected = index === state.selected;
    const shape = el("polygon", {
      points: pointsAttr(obj.polygon),
      fill: obj.colour,
      stroke: obj.colour,
      class: `hotspot${selected ? " selected" : ""}`,
      "data-testid": `hotspot-${obj.slug}`,
      "data-index": index,
    });
    svg.append(shape);
  });
  const obj = current();
  if (obj && obj.polygon.length >= 3 && state.mode === "select") {
    obj.polygon.forEach((point, index) => {
      const [x1, y1] = px(point);
      const [x2, y2] = px(obj.polygon[(index + 1) % obj.polygon.length]);
      svg.append(el("line", {
        x1, y1, x2, y2,
        class: "edge", "data-edge": index, "stroke-width": HIT_PX * 2 * unit,
      }));
    });
    obj.polygon.forEach((point, index) => {
      const [cx, cy] = px(point);
      const handle = el("circle", {
        cx, cy, r: HANDLE_PX * unit,
        class: `vertex${index === state.vertex ? " active" : ""}`,
        tabindex: "0", role: "button",
        "aria-label": `Vertex ${index + 1} of ${obj.polygon.length} of ${obj.label} at ${percent(point)} %`,
        "data-testid": `vertex-${index}`, "data-vertex": index,
      });
      svg.append(handle);
    });
  }
  if (state.mode === "polygon" && state.drawing.length) {
    svg.append(el("polyline", { points: pointsAttr(state.drawing), class: "drawing" }));
    state.drawing.forEach((point, index) => {
      const [cx, cy] = px(point);
      svg.append(el("circle", {
        cx, cy, r: HANDLE_PX * unit,
        class: index === 0 ? "vertex first" : "vertex",
        "data-testid": index === 0 ? "first-vertex" : `new-vertex-${index}`,
        "data-first": index === 0 ? "true" : "false",
      }));
    });
  }
  if (state.box) svg.append(el("polygon", { points: pointsAttr(rectangle(...state.box)), class: "drawing" }));
  renderControls();
}

function renderControls() {
  const obj = current();
  for (const button of document.querySelectorAll("[data-select-object]")) {
    const on = obj && Number(button.dataset.selectObject) === obj.id;
    button.setAttribute("aria-pressed", String(Boolean(on)));
    button.closest("[data-object-row]")?.classList.toggle("selected", Boolean(on));
  }
  for (const mode of ["select", "polygon", "rect"]) q(`mode-${mode}`).setAttribute("aria-pressed", String(state.mode === mode));
  const hasShape = obj && obj.polygon.length >= 3;
  q("finish-polygon").disabled = !(state.mode === "polygon" && state.drawing.length >= 3);
  q("delete-vertex").disabled = !(hasShape && state.vertex !== null && obj.polygon.length > 3);
  q("insert-vertex").disabled = !(hasShape && state.vertex !== null);
  q("delete-polygon").disabled = !hasShape;
  q("undo").disabled = !state.undo.length;
  q("redo").disabled = !state.redo.length;
  q("zoom-level").textContent = `${ZOOMS[state.zoom]}×`;
  root.querySelector("[data-selected-name]").textContent = obj ? `${obj.label} (${obj.slug})` : "none";
  const typed = q("typed-polygon");
  if (document.activeElement !== typed) typed.value = hasShape ? obj.polygon.map(percent).join("; ") : "";
  modeLine.textContent = {
    select: obj ? "Drag a vertex, or the selected shape to move it. Alt/Ctrl-click an edge adds a vertex. Arrow keys nudge (Shift: 10×)." : "Select an object in the list or on the picture.",
    polygon: "Click to place vertices; click the first vertex, press Enter or Done to close. Backspace drops the last point, Escape cancels.",
    rect: "Drag a box on the picture for a rectangle.",
  }[state.mode];
}

// Saves leave one at a time, in the order made (the queue's rule), each tried again while the
// server cannot be reached. The object's polygon is read when its turn comes, so a later edit is
// sent with it.
const saves = new SendQueue({
  send(obj) {
    setStatus(`Saving ${obj.label}…`, "saving");
    return sendJson(obj.url, { body: { polygon: obj.polygon } });
  },
  answered: showSaved,
  onStatus(pending, failures) {
    if (failures) setStatus(`Not saved yet: the server cannot be reached; ${pending} save(s) wait and are tried again.`, "failed");
  },
});

function save(obj) {
  saves.push(obj);
}

async function showSaved(obj, response) {
  const body = await response.json().catch(() => ({}));
  if (!response.ok) {
    const detail = body.detail || body.polygon || `HTTP ${response.status}`;
    setStatus(`Not saved: ${detail}`, "failed");
    return;
  }
  showWarnings(body.hotspot_warnings || []);
  // The badge says what is stored, so it follows each save (an empty polygon removes the hotspot).
  const badge = document.querySelector(`[data-no-hotspot="${obj.id}"]`);
  if (badge) badge.hidden = obj.polygon.length > 0;
  setStatus(`Saved ${obj.label}.`, "saved");
}

function showWarnings(warnings) {
  warningList.replaceChildren(...warnings.map((text) => {
    const item = document.createElement("li");
    item.textContent = text;
    return item;
  }));
  warningList.closest("[data-warnings]").hidden = !warnings.length;
}

// Every finished edit is one undo step and one save.
function commit(obj, before) {
  const after = obj.polygon.map((p) => [...p]);
  if (JSON.stringify(before) === JSON.stringify(after)) return;
  state.undo.push({ id: obj.id, before, after });
  state.redo = [];
  save(obj);
}

function edit(change) {
  const obj = current();
  if (!obj) return;
  const before = obj.polygon.map((p) => [...p]);
  obj.polygon = change(obj.polygon);
  commit(obj, before);
  render();
}

function replay(from, to, key) {
  const step = from.pop();
  if (!step) return;
  to.push(step);
  const index = state.objects.findIndex((obj) => obj.id === step.id);
  const obj = state.objects[index];
  obj.polygon = step[key].map((p) => [...p]);
  state.selected = index;
  state.vertex = null;
  save(obj);
  render();
}

const undo = () => replay(state.undo, state.redo, "before");
const redo = () => replay(state.redo, state.undo, "after");

function select(index) {
  state.selected = index;
  state.vertex = null;
  render();
}

function setMode(mode) {
  if (mode !== "select" && !current()) {
    setStatus("Select an object first: its new shape replaces the old one.", "failed");
    return;
  }
  state.mode = mode;
  state.drawing = [];
  state.box = null;
  render();
}

function finishPolygon() {
  if (state.drawing.length < 3) return;
  const points = state.drawing;
  state.drawing = [];
  state.mode = "select";
  edit(() => points);
}

function addPoint(point) {
  if (state.mode !== "polygon") setMode("polygon");
  if (state.mode === "polygon") {
    state.drawing.push(point);
    render();
  }
}

function nudge(dx, dy) {
  const obj = current();
  if (!obj || obj.polygon.length < 3) return;
  edit((polygon) => {
    if (state.vertex === null) return translate(polygon, dx, dy);
    return polygon.map((p, i) => (i === state.vertex ? clampPoint([p[0] + dx, p[1] + dy]) : p));
  });
}

// The canvas draws itself again when its size changes (see the ResizeObserver below).
const applyZoom = () => {
  frame.style.width = `${ZOOMS[state.zoom] * state.fitWidth}px`;
};

function setZoom(level) {
  state.zoom = Math.max(0, Math.min(ZOOMS.length - 1, level));
  applyZoom();
  render();
}

// Size the picture so that it fits the window below the page's title with its tools above and
// its status line below (warnings and typed coordinates may follow out of view): at 1366 x 768
// a picture as wide as its column would leave its lower part below the fold.
function fit() {
  const borders = scroller.offsetHeight - scroller.clientHeight;
  const box = scroller.getBoundingClientRect();
  const above = box.top - stage.getBoundingClientRect().top;
  const below = statusLine.getBoundingClientRect().bottom - box.bottom;
  const top = root.getBoundingClientRect().top + window.scrollY;
  const roomHeight = window.innerHeight - top - above - below - borders - 8;
  const [fitWidth, fitHeight] = fitSize(
    scroller.offsetWidth - borders, Math.max(FIT_MIN_PX, roomHeight), width, height,
  );
  scroller.style.height = `${fitHeight + borders}px`;
  state.fitWidth = fitWidth;
  applyZoom();
}

// The part of the picture a person can see: inside its scrolled box and inside the window.
function visibleCanvas() {
  const box = scroller.getBoundingClientRect();
  const inside = {
    left: box.left + scroller.clientLeft,
    top: box.top + scroller.clientTop,
    right: box.left + scroller.clientLeft + scroller.clientWidth,
    bottom: box.top + scroller.clientTop + scroller.clientHeight,
  };
  const screen = { left: 0, top: 0, right: window.innerWidth, bottom: window.innerHeight };
  return intersect(svg.getBoundingClientRect(), inside, screen);
}

svg.addEventListener("pointerdown", (event) => {
  if (event.button !== 0) return;
  const point = toImage(event);
  const target = event.target;
  if (state.mode === "polygon") {
    if (target.dataset.first === "true" && state.drawing.length >= 3) finishPolygon();
    else addPoint(point);
    return;
  }
  if (state.mode === "rect") {
    state.box = [point, point];
    svg.setPointerCapture(event.pointerId);
    return;
  }
  const obj = current();
  if (target.dataset.vertex !== undefined) {
    state.vertex = Number(target.dataset.vertex);
    state.drag = { kind: "vertex", start: point, before: obj.polygon.map((p) => [...p]) };
  } else if (obj && target.dataset.edge !== undefined && (event.altKey || event.ctrlKey || event.metaKey)) {
    const box = svg.getBoundingClientRect();
    const edge = nearestEdge(obj.polygon, point, box.width, box.height);
    state.vertex = edge.index + 1;
    edit((polygon) => insertVertex(polygon, edge.index, edge.point));
    return;
  } else if (target.dataset.index !== undefined || target.dataset.edge !== undefined) {
    const index = target.dataset.edge !== undefined ? state.selected : Number(target.dataset.index);
    // A shape moves only once selected: a first press selects it, so a stray drag moves nothing.
    if (index !== state.selected) return select(index);
    state.vertex = null;
    state.drag = { kind: "polygon", start: point, before: obj.polygon.map((p) => [...p]) };
  } else {
    state.vertex = null;
    render();
    return;
  }
  svg.setPointerCapture(event.pointerId);
  render();
});

svg.addEventListener("pointermove", (event) => {
  if (!state.box && !state.drag) return;
  const point = toImage(event);
  if (state.box) {
    state.box[1] = point;
  } else {
    const obj = current();
    const { before, start, kind } = state.drag;
    obj.polygon = kind === "vertex"
      ? before.map((p, i) => (i === state.vertex ? point : p))
      : translate(before, point[0] - start[0], point[1] - start[1]);
  }
  render();
});

// A drag let go where the picture cannot be seen is undone and said, never kept unseen.
function pointerDropped(reason) {
  if (state.drag) current().polygon = state.drag.before;
  state.box = null;
  state.drag = null;
  setStatus(`Nothing changed: ${reason}. Scroll the picture or zoom out (Fit), then try again.`, "failed");
  render();
}

function pointerEnd(event) {
  if (!state.box && !state.drag) return;
  if (event.type === "pointercancel") return pointerDropped("the browser interrupted the drag");
  if (!contains(visibleCanvas(), event.clientX, event.clientY)) {
    return pointerDropped("the pointer was let go outside the visible picture");
  }
  if (state.box) {
    const [start, end] = state.box;
    state.box = null;
    const box = svg.getBoundingClientRect();
    if (Math.abs(end[0] - start[0]) * box.width >= 3 && Math.abs(end[1] - start[1]) * box.height >= 3) {
      state.mode = "select";
      edit(() => rectangle(start, end));
    } else render();
  } else if (state.drag) {
    const { before } = state.drag;
    state.drag = null;
    commit(current(), before);
    render();
  }
}
svg.addEventListener("pointerup", pointerEnd);
svg.addEventListener("pointercancel", pointerEnd);

svg.addEventListener("focusin", (event) => {
  if (event.target.dataset.vertex !== undefined) {
    state.vertex = Number(event.target.dataset.vertex);
    renderControls();
    for (const handle of svg.querySelectorAll(".vertex")) handle.classList.toggle("active", handle === event.target);
  }
});

root.addEventListener("keydown", (event) => {
  if (event.target.matches("input, textarea, select")) return;
  const key = event.key;
  const ctrl = event.ctrlKey || event.metaKey;
  if (ctrl && (key === "z" || key === "Z")) return event.preventDefault(), event.shiftKey ? redo() : undo();
  if (ctrl && (key === "y" || key === "Y")) return event.preventDefault(), redo();
  if (ctrl) return;
  if (key === "+") return setZoom(state.zoom + 1);
  if (key === "-" || key === "−") return setZoom(state.zoom - 1);
  if (key === "=") return setZoom(0);
  if (state.mode === "polygon") {
    if (key === "Enter") return event.preventDefault(), finishPolygon();
    if (key === "Escape") return setMode("select");
    if (key === "Backspace") return event.preventDefault(), state.drawing.pop(), render();
  }
  if (key === "Escape" && state.mode === "rect") return setMode("select");
  const arrows = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
  if (arrows[key] && state.mode === "select" && current()) {
    event.preventDefault();
    const box = svg.getBoundingClientRect();
    const factor = event.shiftKey ? 10 : 1;
    nudge((arrows[key][0] * factor) / box.width, (arrows[key][1] * factor) / box.height);
    svg.querySelector(`[data-vertex="${state.vertex}"]`)?.focus();
    return;
  }
  if ((key === "Delete" || key === "Backspace") && state.vertex !== null && current()) {
    event.preventDefault();
    deleteVertex();
  }
});

function deleteVertex() {
  const obj = current();
  if (!obj || state.vertex === null) return;
  if (obj.polygon.length <= 3) {
    setStatus("A hotspot keeps at least 3 vertices: delete the polygon instead.", "failed");
    return;
  }
  const index = state.vertex;
  state.vertex = null;
  edit((polygon) => removeVertex(polygon, index));
}

const on = (id, handler) => q(id).addEventListener("click", handler);
on("mode-select", () => setMode("select"));
on("mode-polygon", () => setMode("polygon"));
on("mode-rect", () => setMode("rect"));
on("finish-polygon", finishPolygon);
on("undo", undo);
on("redo", redo);
on("zoom-in", () => setZoom(state.zoom + 1));
on("zoom-out", () => setZoom(state.zoom - 1));
on("zoom-reset", () => setZoom(0));
on("delete-vertex", deleteVertex);
on("insert-vertex", () => {
  const obj = current();
  if (!obj || state.vertex === null) return;
  const index = state.vertex;
  const point = midpoint(obj.polygon[index], obj.polygon[(index + 1) % obj.polygon.length]);
  state.vertex = index + 1;
  edit((polygon) => insertVertex(polygon, index, point));
});
on("delete-polygon", () => {
  state.vertex = null;
  edit(() => []);
});

function typed(inputId, action) {
  const input = q(inputId);
  try {
    action(input.value);
    input.setCustomValidity("");
    if (inputId === "typed-point") input.value = "";
  } catch (error) {
    input.setCustomValidity(error.message);
    setStatus(error.message, "failed");
  }
}
on("add-point", () => typed("typed-point", (text) => {
  if (!current()) throw new Error("Select an object first.");
  addPoint(parsePoint(text));
}));
on("set-polygon", () => typed("typed-polygon", (text) => {
  if (!current()) throw new Error("Select an object first.");
  const polygon = parsePolygon(text);
  state.mode = "select";
  state.drawing = [];
  edit(() => polygon);
}));
q("typed-point").addEventListener("keydown", (event) => {
  if (event.key === "Enter") {
    event.preventDefault();
    q("add-point").click();
  }
});

// One listener for the list, so that the rows of objects added in place select too.
document.querySelector("[data-testid=object-list]").addEventListener("click", (event) => {
  const button = event.target.closest("[data-select-object]");
  if (!button) return;
  select(state.objects.findIndex((obj) => obj.id === Number(button.dataset.selectObject)));
  svg.focus();
});

document.addEventListener("object-added", (event) => {
  state.objects.push({ ...event.detail, polygon: [] });
  render();
});

new ResizeObserver(() => render()).observe(svg);
window.addEventListener("resize", fit);
showWarnings(data.warnings);
fit();
const initial = state.objects.findIndex((obj) => obj.id === Number(root.dataset.initialObject));
if (initial >= 0) state.selected = initial;
render();
