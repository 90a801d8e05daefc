// Play one trial of the headphone check once, light up each of its three sounds as it plays,
// and open the answers when it has ended. A trial that cannot play is reported with Try again.

import { PlaybackProblem, onClipError } from "./playback.js";

const box = document.querySelector("[data-screen]");
const play = box.querySelector("[data-play]");
const answers = [...box.querySelectorAll("[data-answer]")];
const marks = [...box.querySelectorAll("[data-interval]")];
const status = box.querySelector("[data-now-playing]");
const starts = box.dataset.starts.split(",").map(Number);
const length = Number(box.dataset.length);
const stallMs = Number(box.dataset.stallSeconds) * 1000;
let clip = null;
let watchdog = null;

function light(index) {
  marks.forEach((mark, i) => mark.classList.toggle("playing", i === index));
}

function playing(time) {
  return starts.findIndex((start) => time >= start && time < start + length);
}

function fail(failed) {
  if (clip !== failed) return;
  clip = null;
  window.clearTimeout(watchdog);
  failed.pause();
  light(-1);
  status.textContent = "";
  play.disabled = false;
  problem.show();
}

function start() {
  problem.hide();
  clip?.pause();
  const current = new Audio(box.dataset.soundUrl);
  clip = current;
  play.disabled = true;
  onClipError(current, () => fail(current));
  window.clearTimeout(watchdog);
  watchdog = window.setTimeout(() => fail(current), stallMs);
  let shown = -1;
  current.addEventListener("playing", () => window.clearTimeout(watchdog));
  current.addEventListener("timeupdate", () => {
    const index = playing(current.currentTime);
    if (index === shown) return;
    shown = index;
    light(index);
    if (index >= 0) status.textContent = `Sound ${index + 1} of 3`;
  });
  current.addEventListener("ended", () => {
    if (clip !== current) return;
    light(-1);
    status.textContent = "Now choose your answer.";
    for (const answer of answers) answer.disabled = false;
    answers[0].focus();
  });
  current.play().catch(() => fail(current));
}

const problem = new PlaybackProblem(box.querySelector("[data-problem]"), {
  retry: start,
  beforeExit: () => clip?.pause(),
});
play.addEventListener("click", start);
// The button comes disabled, so that a click before this script ran is not lost on nothing.
play.disabled = false;
