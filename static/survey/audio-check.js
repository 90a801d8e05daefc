// Play the sound check's spoken word when the participant asks for it. A word that cannot play
// is reported with Try again, and after a second failure with the listen step's way out.

import { clipFor, onClipError, PlaybackProblem } from "./playback.js";

const box = document.querySelector("[data-audio-check]");
const button = box.querySelector("[data-play-word]");
const sources = JSON.parse(document.getElementById("audio-check-sources").textContent);
const stallMs = Number(box.dataset.stallSeconds) * 1000;
let clip = null;
let watchdog = null;

function fail(failed) {
  // Late events of a clip given up on are ignored.
  if (clip !== failed) return;
  clip = null;
  window.clearTimeout(watchdog);
  failed.pause();
  if (button) button.disabled = false;
  problem.show();
}

function play() {
  problem.hide();
  clip?.pause();
  const current = clipFor(sources);
  clip = current;
  onClipError(current, () => fail(current));
  // A word that has not started after stallMs (a request that never answers) has failed.
  window.clearTimeout(watchdog);
  watchdog = window.setTimeout(() => fail(current), stallMs);
  current.addEventListener("playing", () => window.clearTimeout(watchdog));
  current.play().catch(() => fail(current));
}

const problem = new PlaybackProblem(box.querySelector("[data-problem]"), {
  retry: play,
  beforeExit: () => undefined,
});
button?.addEventListener("click", play);
