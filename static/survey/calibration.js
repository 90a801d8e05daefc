// Play the calibration noise in a loop while the participant sets their volume; Continue opens
// once it plays. A sound that cannot play is reported with Try again, then the way out.

import { PlaybackProblem, onClipError } from "./playback.js";

const box = document.querySelector("[data-calibration]");
const button = box.querySelector("[data-play-sound]");
const next = box.querySelector("[data-continue]");
const stallMs = Number(box.dataset.stallSeconds) * 1000;
let clip = null;
let watchdog = null;

function stop() {
  clip?.pause();
  button.textContent = "Play sound";
  button.setAttribute("aria-pressed", "false");
}

function fail(failed) {
  if (clip !== failed) return;
  clip = null;
  window.clearTimeout(watchdog);
  failed.pause();
  stop();
  problem.show();
}

function start() {
  problem.hide();
  if (!clip) {
    const current = new Audio(box.dataset.soundUrl);
    current.loop = true;
    clip = current;
    onClipError(current, () => fail(current));
    current.addEventListener("playing", () => {
      window.clearTimeout(watchdog);
      next.disabled = false;
    });
  }
  const current = clip;
  window.clearTimeout(watchdog);
  watchdog = window.setTimeout(() => fail(current), stallMs);
  button.textContent = "Stop sound";
  button.setAttribute("aria-pressed", "true");
  current.play().catch(() => fail(current));
}

const problem = new PlaybackProblem(box.querySelector("[data-problem]"), {
  retry: start,
  beforeExit: stop,
});
button.addEventListener("click", () => (clip && !clip.paused ? stop() : start()));
// The button comes disabled, so that a click before this script ran is not lost on nothing.
button.disabled = false;
box.querySelector("[data-calibrated]").addEventListener("submit", stop);
