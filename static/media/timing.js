// Word timing, pure: which word plays at a time, how far a boundary may move, what to play
// around it. No DOM here, so that node --test checks it.

// The index of the word being spoken at time t (seconds), or -1 between and outside words.
// words: [{start, end}] in order, without overlaps; untimed words (start null) are skipped.
export function wordAt(words, t) {
  let low = 0;
  let high = words.length - 1;
  while (low <= high) {
    const middle = (low + high) >> 1;
    const word = words[middle];
    if (word.start == null) {
      // Untimed words are rare: look through the rest in order.
      return words.findIndex((w) => w.start != null && w.start <= t && t < w.end);
    }
    if (t < word.start) high = middle - 1;
    else if (t >= word.end) low = middle + 1;
    else return middle;
  }
  return -1;
}

// The timed words of a monologue's utterances, in order, each knowing its utterance.
export function timedWords(utterances) {
  const words = [];
  for (const utterance of utterances) {
    for (const word of utterance.words) {
      if (word.start != null) words.push({ ...word, utterance: utterance.id });
    }
  }
  return words;
}

// Two edges closer than this are one boundary (a word that ends where the next one starts).
export const TOUCHING = 0.0005;

// The boundaries between and around timed words, in time order: {time, left, right}, where left
// is the index of the word that ends there and right of the one that starts there (null: none,
// a pause on that side). A word that ends where the next starts makes one boundary, moved as one.
export function boundaries(words) {
  const found = [];
  words.forEach((word, i) => {
    const last = found[found.length - 1];
    if (last && last.left === i - 1 && last.right === null && Math.abs(last.time - word.start) < TOUCHING) {
      last.right = i;
    } else {
      found.push({ time: word.start, left: null, right: i });
    }
    found.push({ time: word.end, left: i, right: null });
  });
  return found;
}

// The lowest and highest time a boundary may take: within the words on either side of it and
// the pauses' neighbours, within the recording. The server checks the same.
export function boundaryLimits(words, boundary, duration) {
  const { left, right } = boundary;
  const low = left !== null ? words[left].start : right > 0 ? words[right - 1].end : 0;
  const high =
    right !== null ? words[right].end : left + 1 < words.length ? words[left + 1].start : duration;
  return [low, high];
}

// The time kept within the limits, to the millisecond.
export function clampBoundary(t, [low, high]) {
  return Math.round(Math.min(high, Math.max(low, t)) * 1000) / 1000;
}

// What to play to hear a boundary: the word before it and the word after it.
export function aroundBoundary(words, boundary) {
  const { left, right, time } = boundary;
  const before = left !== null ? left : right > 0 ? right - 1 : null;
  const after = right !== null ? right : left + 1 < words.length ? left + 1 : null;
  return [before !== null ? words[before].start : time, after !== null ? words[after].end : time];
}

// The word and edge the server is told to move for a boundary: the word ending there, else the
// one starting there (the server moves a touching neighbour with it).
export function boundaryEdge(words, boundary) {
  return boundary.left !== null
    ? { word: words[boundary.left].id, edge: "end" }
    : { word: words[boundary.right].id, edge: "start" };
}

// A time as the view shows it: seconds to the millisecond.
export function formatSeconds(t) {
  return `${t.toFixed(3)} s`;
}
