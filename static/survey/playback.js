// What the listen step and the sound check share: a clip of several sources (or the listen
// step's video), and the failure box with Try again and, after a second failure, the way out
// that ends the study as a technical problem (the server answers with the participant's code
// or the way back to their platform).

const FIRST_FAILURE =
  "The recording could not be played. Check that you are online and that your sound is on, " +
  "then press Try again.";
const NEXT_FAILURE =
  "The recording could still not be played. You can try once more, or end the study here: " +
  "the next page tells you what happens then.";

export function clipFor(sources, url = "") {
  if (sources.length < 2) return new Audio(sources.length ? sources[0].url : url);
  // The browser tries each source in turn: one that cannot play Ogg or WebM (Safari, iOS), or
  // fails to load it, falls back to the next one (AAC or MP3).
  const clip = new Audio();
  for (const source of sources) {
    const element = document.createElement("source");
    element.src = source.url;
    if (source.type) element.type = source.type;
    clip.append(element);
  }
  return clip;
}

export function videoFor(frame, sources) {
  // A fresh element each time, in place of the last: a given-up clip's late events stay its own.
  const shown = frame.querySelector("video");
  const clip = shown.cloneNode(false);
  for (const source of sources) {
    const element = document.createElement("source");
    element.src = source.url;
    if (source.type) element.type = source.type;
    clip.append(element);
  }
  // No seeking: no controls, and no menu that offers them (the server serves no byte ranges,
  // so the file is not seekable either).
  clip.addEventListener("contextmenu", (event) => event.preventDefault());
  shown.replaceWith(clip);
  return clip;
}

export function onClipError(clip, handler) {
  // With <source> children, a failure is reported by the last source, not by the clip.
  clip.querySelector("source:last-of-type")?.addEventListener("error", handler);
  clip.addEventListener("error", handler);
}

export class PlaybackProblem {
  // retry() is called by Try again; beforeExit(form) fills the exit form and returns a promise
  // that settles once what must reach the server first has been sent.
  constructor(box, { retry, beforeExit }) {
    this.box = box;
    this.message = box.querySelector("[data-problem-message]");
    this.retryButton = box.querySelector("[data-retry]");
    this.exitForm = box.querySelector("[data-problem-exit]");
    this.failures = 0;
    this.retryButton.addEventListener("click", retry);
    this.exitForm.addEventListener("submit", (event) => {
      event.preventDefault();
      if (this.exitForm.dataset.sending) return;
      this.exitForm.dataset.sending = "true";
      this.exitForm.elements.t.value = Math.round(performance.now());
      Promise.resolve(beforeExit(this.exitForm)).then(() => this.exitForm.submit());
    });
  }

  show() {
    this.failures += 1;
    this.message.textContent = this.failures > 1 ? NEXT_FAILURE : FIRST_FAILURE;
    this.box.hidden = false;
    this.retryButton.disabled = false;
    this.exitForm.hidden = this.failures < 2;
    this.retryButton.focus();
  }

  hide() {
    this.box.hidden = true;
    this.retryButton.disabled = true;
  }
}
