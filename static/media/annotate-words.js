// The annotation page: a play button per timed utterance lights up its words while they play.

import { setUpWordsAloud } from "./words-aloud.js";

setUpWordsAloud({
  timing: JSON.parse(document.getElementById("timing-data").textContent),
  audio: document.querySelector("[data-recording]"),
  textOf: (id) => document.querySelector(`.utterance-text[data-utterance="${id}"]`),
});
