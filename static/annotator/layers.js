// Further layers of the annotation page (the cue lane) plug in here: a layer's own module,
// loaded before annotate.js only on the pages that have it, registers how to make the layer,
// and the page makes it with what it shares (its saving, its objects, its read-only state).

export const layerFactories = new Map();

// make(page) -> the layer: {setCues, applyLocally, confirm, takesObject, chooseObject, onKey, render}.
export function registerLayer(name, make) {
  layerFactories.set(name, make);
}
