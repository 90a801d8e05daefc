// Play the prefix's utterances in sequence from a user gesture, without seeking, and log it;
// a prefix cut from a video recording is one part, watched in the page's video frame.
// A recording that fails or stalls is reported with a retry; after a second failure the
// participant may end the study, which the server records as a technical problem.
// The server renders what its event log allows: a run cut short by a reload resumes at the
// part after the last one heard, and no Play at all once the replay policy is used up.

import { EventLog } from "./events.js";
import { clipFor, onClipError, PlaybackProblem, videoFor } from "./playback.js";

const player = document.querySelector("[data-player]");
const playButton = player.querySelector("[data-play]");
const status = player.querySelector("[data-player-status]");
const progress = player.querySelector("[data-player-progress]");
const continueButton = document.querySelector("[data-continue]");
const videoFrame = document.querySelector("[data-video-frame]");
const tracks = JSON.parse(document.getElementById("survey-audio").textContent);
const runsLeftText = player.dataset.runsLeft;
const stallMs = Number(player.dataset.stallSeconds) * 1000;
const log = new EventLog(player.dataset.eventsUrl);

// Further runs the policy allows (the run cut short included) and where the next one starts.
let runsLeft = runsLeftText === "" ? Infinity : Number(runsLeftText);
let resumeIndex = Math.max(0, Number(player.dataset.resumeAt || 1) - 1);
let index = 0;
let audio = null;
let playing = false;
let segmentStart = null;
let hiddenAt = null;
let watchdog = null;
let sent = Promise.resolve();

function playedSeconds(clip) {
  if (segmentStart === null || !clip) return 0;
  const seconds = Math.max(0, clip.currentTime - segmentStart);
  segmentStart = clip.currentTime;
  return Math.round(seconds * 1000) / 1000;
}

function disarm() {
  window.clearTimeout(watchdog);
  watchdog = null;
}

function finishRun() {
  playing = false;
  runsLeft -= 1;
  status.textContent = runsLeft > 0 ? "Finished. You may play it again." : "Finished.";
  continueButton.disabled = false;
  continueButton.focus();
  if (runsLeft > 0) {
    playButton.textContent = "Play again";
    playButton.disabled = false;
  } else {
    // Gone, not just disabled: the server will not take another play either.
    playButton.disabled = true;
    playButton.hidden = true;
  }
  log.flush();
}

function fail(track) {
  // The clip is dropped first, so its late events (a rejected play(), a pause) are ignored.
  const clip = audio;
  audio = null;
  disarm();
  playing = false;
  if (clip) {
    const seconds = playedSeconds(clip);
    if (seconds > 0) log.add("pause", { utterance: track.utterance, value: seconds });
    clip.pause();
  }
  log.add("error", { utterance: track.utterance });
  sent = log.flush();
  playButton.disabled = true;
  status.textContent = `Stopped at part ${index + 1} of ${tracks.length}.`;
  problem.show();
}

function arm(clip, track) {
  // A clip that waits for data longer than stallMs has failed.
  if (watchdog !== null) return;
  watchdog = window.setTimeout(() => {
    if (audio === clip) fail(track);
  }, stallMs);
}

function start(clip, track) {
  disarm();
  arm(clip, track);
  clip.play().catch(() => {
    if (audio === clip) fail(track);
  });
}

function playTrack(i) {
  index = i;
  const track = tracks[i];
  const clip =
    track.video && videoFrame
      ? videoFor(videoFrame, track.sources || [])
      : clipFor(track.sources || [], track.url);
  audio = clip;
  onClipError(clip, () => {
    if (audio === clip) fail(track);
  });
  clip.preload = "auto";
  segmentStart = 0;
  let position = 0;
  // Events of a clip given up after a failure are ignored.
  const on = (name, handler) =>
    clip.addEventListener(name, () => {
      if (audio === clip) handler();
    });
  on("play", () => log.add("play", { utterance: track.utterance }));
  on("playing", disarm);
  on("timeupdate", () => {
    // Only a moving position proves the clip plays: "stalled" may come while the buffer lasts.
    if (clip.currentTime > position) disarm();
    position = clip.currentTime;
  });
  on("waiting", () => arm(clip, track));
  on("stalled", () => arm(clip, track));
  on("pause", () => {
    disarm();
    if (!clip.ended) log.add("pause", { utterance: track.utterance, value: playedSeconds(clip) });
  });
  on("ended", () => {
    disarm();
    log.add("ended", { utterance: track.utterance, value: playedSeconds(clip) });
    // Sent at once: after a reload the server resumes the run after the last part heard.
    log.flush();
    progress.value = i + 1;
    if (i + 1 < tracks.length) {
      playTrack(i + 1);
    } else {
      finishRun();
    }
  });
  status.textContent = `Playing part ${i + 1} of ${tracks.length}…`;
  start(clip, track);
}

playButton?.addEventListener("click", () => {
  if (playing) return;
  if (audio && !audio.ended && audio.paused && audio.currentTime > 0) {
    // Resume after the browser paused the clip (a phone call, a background tab).
    playing = true;
    playButton.disabled = true;
    status.textContent = `Playing part ${index + 1} of ${tracks.length}…`;
    start(audio, tracks[index]);
    return;
  }
  if (runsLeft <= 0) return;
  playing = true;
  playButton.disabled = true;
  const from = resumeIndex;
  resumeIndex = 0;
  progress.value = from;
  playTrack(from);
});

const problem = new PlaybackProblem(document.querySelector("[data-problem]"), {
  retry() {
    if (playing) return;
    // The failed part starts again from its beginning; the parts before it were heard.
    playing = true;
    problem.hide();
    playTrack(index);
  },
  beforeExit(form) {
    form.elements.utterance.value = tracks.length ? tracks[index].utterance : "";
    // The failures reach the event log before the participation ends and stops taking events.
    return sent.then(() => log.flush());
  },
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

// Without tracks after a run was heard, the server has already said so on the page.
if (!tracks.length && Number(player.dataset.heard) === 0) {
  status.textContent = "There is nothing to play.";
  continueButton.disabled = false;
}
