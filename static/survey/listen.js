// Play the prefix's utterances in sequence from a user gesture, without seeking, and log it.

import { EventLog } from "./events.js";

const player = document.querySelector("[data-player]");
const playButton = player.querySelector("[data-play]");
const status = player.querySelector("[data-player-status]");
const progress = player.querySelector("[data-player-progress]");
const continueButton = document.querySelector("[data-continue]");
const tracks = JSON.parse(document.getElementById("survey-audio").textContent);
const replay = player.dataset.replay;
const log = new EventLog(player.dataset.eventsUrl);

let index = 0;
let audio = null;
let playing = false;
let runs = 0;
let segmentStart = null;
let hiddenAt = null;

function playedSeconds() {
  if (segmentStart === null || !audio) return 0;
  const seconds = Math.max(0, audio.currentTime - segmentStart);
  segmentStart = audio.currentTime;
  return Math.round(seconds * 1000) / 1000;
}

function mayReplay() {
  if (replay === "unlimited") return true;
  if (replay === "once") return runs < 2;
  return false;
}

function finishRun() {
  playing = false;
  status.textContent = "Finished.";
  continueButton.disabled = false;
  continueButton.focus();
  if (mayReplay()) {
    playButton.textContent = "Play again";
    playButton.disabled = false;
  } else {
    playButton.disabled = true;
  }
  log.flush();
}

function playTrack(i) {
  index = i;
  const track = tracks[i];
  audio = new Audio(track.url);
  audio.preload = "auto";
  segmentStart = 0;
  audio.addEventListener("play", () => {
    log.add("play", { utterance: track.utterance });
  });
  audio.addEventListener("pause", () => {
    if (!audio.ended) log.add("pause", { utterance: track.utterance, value: playedSeconds() });
  });
  audio.addEventListener("ended", () => {
    log.add("ended", { utterance: track.utterance, value: playedSeconds() });
    progress.value = i + 1;
    if (i + 1 < tracks.length) {
      playTrack(i + 1);
    } else {
      finishRun();
    }
  });
  audio.addEventListener("error", () => {
    log.add("error", { utterance: track.utterance });
    status.textContent = "The recording could not be played. Please reload the page.";
    playing = false;
    playButton.disabled = false;
  });
  status.textContent = `Playing part ${i + 1} of ${tracks.length}…`;
  audio.play().catch(() => {
    playing = false;
    playButton.disabled = false;
    status.textContent = "Press Play to start the recording.";
  });
}

playButton.addEventListener("click", () => {
  if (playing) return;
  if (audio && !audio.ended && audio.paused && audio.currentTime > 0) {
    // Resume after the browser paused the clip (a phone call, a background tab).
    playing = true;
    playButton.disabled = true;
    audio.play();
    return;
  }
  playing = true;
  runs += 1;
  playButton.disabled = true;
  progress.value = 0;
  playTrack(0);
});

document.addEventListener("visibilitychange", () => {
  if (!playing) return;
  if (document.hidden) {
    hiddenAt = performance.now();
    log.add("hidden", { utterance: tracks[index].utterance });
  } else if (hiddenAt !== null) {
    const seconds = Math.round(performance.now() - hiddenAt) / 1000;
    hiddenAt = null;
    log.add("visible", { utterance: tracks[index].utterance, value: seconds });
    if (audio && audio.paused && !audio.ended) {
      playButton.disabled = false;
      status.textContent = "Paused. Press Play to continue.";
      playing = false;
    }
  }
});

if (!tracks.length) {
  status.textContent = "There is nothing to play.";
  continueButton.disabled = false;
}
