// The builder's timing page of a monologue: words light up while they play; the waveform view
// corrects their boundaries.

import { setUpWaveform } from "./waveform.js";
import { setUpWordsAloud } from "./words-aloud.js";

const timing = JSON.parse(document.getElementById("timing-data").textContent);
const audio = document.querySelector("[data-recording]");
const status = document.querySelector("[data-live-status]");
const pageError = document.querySelector("[data-page-error]");

function say(message) {
  status.textContent = message;
}

function showError(message) {
  pageError.textContent = message;
  pageError.hidden = !message;
}

function showTimes() {
  for (const utterance of timing.utterances) {
    const times = document.querySelector(`[data-utterance-times="${utterance.id}"]`);
    if (times && utterance.start != null) {
      times.textContent = `${utterance.start.toFixed(3)}–${utterance.end.toFixed(3)} s`;
    }
  }
}

setUpWordsAloud({
  timing,
  audio,
  textOf: (id) => document.querySelector(`[data-utterance-text="${id}"]`),
});

const root = document.querySelector("[data-waveform]");
if (root) {
  setUpWaveform({
    root,
    timing,
    audio,
    say: (message) => {
      say(message);
      showTimes();
    },
    showError,
  });
}
