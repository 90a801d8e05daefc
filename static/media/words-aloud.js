// Play an utterance from its monologue's recording and light up each word while it is spoken.
// The word is marked with the CSS Custom Highlight API, so the text's own markup (the annotation
// page's mention spans) is never touched; without that API the words simply do not light up.

import { toUnits } from "../annotator/offsets.js";
import { wordAt } from "./timing.js";

export const HIGHLIGHT = "spoken-word";

// The DOM range of characters [start, end) (UTF-16) of element's text, across its text nodes.
function rangeOf(element, start, end) {
  const range = document.createRange();
  const walker = document.createTreeWalker(element, NodeFilter.SHOW_TEXT);
  let seen = 0;
  let begun = false;
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    const length = node.data.length;
    if (!begun && start <= seen + length) {
      range.setStart(node, start - seen);
      begun = true;
    }
    if (begun && end <= seen + length) {
      range.setEnd(node, end - seen);
      return range;
    }
    seen += length;
  }
  return null;
}

function light(element, word) {
  if (!window.CSS?.highlights) return;
  if (!word) {
    CSS.highlights.delete(HIGHLIGHT);
    return;
  }
  const text = element.textContent;
  const range = rangeOf(element, toUnits(text, word.charStart), toUnits(text, word.charEnd));
  if (range) CSS.highlights.set(HIGHLIGHT, new Highlight(range));
}

// timing: {utterances: [{id, start, end, words: [{start, end, charStart, charEnd}]}]};
// audio: the recording's <audio>; buttons: [data-play-utterance=id]; textOf(id): the element
// holding that utterance's text.
export function setUpWordsAloud({ timing, audio, textOf, onWord = () => {} }) {
  const byId = new Map(timing.utterances.map((u) => [String(u.id), u]));
  let playing = null; // {utterance, button, element, words, index}
  let frame = 0;

  function stop() {
    if (!playing) return;
    window.cancelAnimationFrame(frame);
    audio.pause();
    playing.button.setAttribute("aria-pressed", "false");
    playing.button.textContent = playing.label;
    playing.element.removeAttribute("data-speaking");
    light(playing.element, null);
    playing = null;
  }

  function follow() {
    if (!playing) return;
    const t = audio.currentTime;
    if (t >= playing.utterance.end || audio.ended) {
      stop();
      return;
    }
    const index = wordAt(playing.words, t);
    if (index !== playing.index) {
      playing.index = index;
      const word = index >= 0 ? playing.words[index] : null;
      light(playing.element, word);
      if (word) playing.element.dataset.speaking = word.index;
      else playing.element.removeAttribute("data-speaking");
      onWord(playing.utterance, word);
    }
    frame = window.requestAnimationFrame(follow);
  }

  async function play(button) {
    const utterance = byId.get(button.dataset.playUtterance);
    const again = playing?.button === button;
    stop();
    if (again || !utterance) return;
    const words = utterance.words.filter((w) => w.start != null);
    playing = { utterance, button, element: textOf(utterance.id), words, index: -2, label: button.textContent };
    button.setAttribute("aria-pressed", "true");
    button.textContent = button.dataset.stopLabel || "Stop";
    audio.currentTime = utterance.start;
    try {
      await audio.play();
    } catch {
      stop();
      return;
    }
    follow();
  }

  document.querySelectorAll("[data-play-utterance]").forEach((button) => {
    if (!byId.get(button.dataset.playUtterance)?.words.some((w) => w.start != null)) return;
    button.hidden = false;
    button.addEventListener("click", () => play(button));
  });
  // Paused from elsewhere (the waveform's own playing, the media keys): this one is over.
  audio.addEventListener("pause", () => {
    if (playing && audio.paused) stop();
  });
  return { stop };
}
