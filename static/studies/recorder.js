// Record an utterance in the browser (MediaRecorder), play the take back, re-record or keep it.

import { postForm } from "../common/form-post.js";

// Safari records MP4 (AAC); Chromium WebM; Firefox Ogg or WebM. MP4 first: it plays everywhere.
const TYPES = ["audio/mp4", "audio/webm;codecs=opus", "audio/ogg;codecs=opus"];
const SUFFIXES = { "audio/mp4": ".m4a", "audio/webm": ".webm", "audio/ogg": ".ogg" };

export function recordingType() {
  return TYPES.find((type) => window.MediaRecorder.isTypeSupported(type)) || "";
}

function suffixOf(type) {
  return SUFFIXES[type.split(";")[0].trim()] || ".webm";
}

function setUp(box, { say, showError, stored }) {
  const recordButton = box.querySelector("[data-record]");
  const stopButton = box.querySelector("[data-stop]");
  const keepButton = box.querySelector("[data-keep]");
  const take = box.querySelector("[data-take]");
  const note = box.querySelector("[data-record-status]");
  const utterance = box.closest("[data-item]").dataset.item;
  let recorder = null;
  let blob = null;
  let started = 0;
  let timer = null;

  function release() {
    if (recorder) recorder.stream.getTracks().forEach((track) => track.stop());
    window.clearInterval(timer);
  }

  recordButton.addEventListener("click", async () => {
    let stream;
    try {
      stream = await navigator.mediaDevices.getUserMedia({ audio: true });
    } catch {
      note.textContent = "The microphone could not be opened (allow it in the browser).";
      return;
    }
    const type = recordingType();
    recorder = new MediaRecorder(stream, type ? { mimeType: type } : {});
    const chunks = [];
    recorder.addEventListener("dataavailable", (event) => {
      if (event.data.size) chunks.push(event.data);
    });
    recorder.addEventListener("stop", () => {
      release();
      blob = new Blob(chunks, { type: recorder.mimeType || type });
      if (take.src) URL.revokeObjectURL(take.src);
      take.src = URL.createObjectURL(blob);
      take.hidden = false;
      keepButton.hidden = false;
      keepButton.disabled = false;
      stopButton.hidden = true;
      recordButton.hidden = false;
      recordButton.textContent = "Record again";
      recordButton.focus();
      note.textContent = `Recorded ${((Date.now() - started) / 1000).toFixed(1)} s: listen, then keep it or record again.`;
    });
    recorder.start(250);
    started = Date.now();
    timer = window.setInterval(() => {
      note.textContent = `Recording… ${Math.floor((Date.now() - started) / 1000)} s`;
    }, 500);
    note.textContent = "Recording…";
    recordButton.hidden = true;
    keepButton.hidden = true;
    stopButton.hidden = false;
    stopButton.focus();
  });

  stopButton.addEventListener("click", () => {
    if (recorder && recorder.state !== "inactive") recorder.stop();
  });

  keepButton.addEventListener("click", async () => {
    if (!blob) return;
    keepButton.disabled = true;
    note.textContent = "Saving…";
    const answer = await postForm(
      { action: "audio-upload", utterance },
      { name: "audio", blob, filename: `recording${suffixOf(blob.type)}` },
    );
    if (!answer.ok) {
      keepButton.disabled = false;
      note.textContent = answer.error || "The recording was not saved.";
      showError(answer.error || "The recording was not saved.");
      return;
    }
    say(answer.message);
    note.textContent = answer.message;
    keepButton.hidden = true;
    take.hidden = true;
    stored("utterance", { id: utterance }, answer);
  });
}

export function setUpRecorders(hooks) {
  if (!window.MediaRecorder || !navigator.mediaDevices?.getUserMedia) return;
  document.querySelectorAll("[data-recorder]").forEach((box) => {
    box.hidden = false;
    setUp(box, hooks);
  });
}
