// The cue lane's arithmetic, pure: word boundaries to snap to, time <-> position, the
// interval being marked, one row per kind, the keys of the kinds. No DOM here (node --test).

// Two edges closer than this are one boundary (a word that ends where the next one starts).
const SAME = 0.0005;

// The times a cue may snap to: 0, every timed word's start and end, and the recording's end,
// sorted, each once. utterances: [{words: [{start, end}]}] (start null: not timed).
export function snapTimes(utterances, duration) {
  const times = [0];
  for (const utterance of utterances) {
    for (const word of utterance.words) {
      if (word.start == null) continue;
      times.push(word.start, word.end);
    }
  }
  if (duration > 0) times.push(duration);
  times.sort((a, b) => a - b);
  const unique = [];
  for (const t of times) {
    if (!unique.length || t - unique[unique.length - 1] > SAME) unique.push(t);
  }
  return unique;
}

// The boundary nearest to t (the earlier of two as near); t itself when there is none.
export function snap(t, times) {
  if (!times.length) return t;
  let low = 0;
  let high = times.length - 1;
  while (high - low > 1) {
    const middle = (low + high) >> 1;
    if (times[middle] <= t) low = middle;
    else high = middle;
  }
  return Math.abs(times[high] - t) < Math.abs(t - times[low]) ? times[high] : times[low];
}

// The boundary after t (step = 1) or before it (step = -1), or t itself at either end.
export function stepBoundary(t, times, step) {
  if (step > 0) return times.find((b) => b > t + SAME) ?? t;
  for (let i = times.length - 1; i >= 0; i -= 1) if (times[i] < t - SAME) return times[i];
  return t;
}

export function clamp(t, duration) {
  return Math.min(Math.max(t, 0), duration);
}

// Where time t is on a lane width pixels wide showing [0, duration], and back.
export function timeToX(t, duration, width) {
  return duration > 0 ? (t / duration) * width : 0;
}

export function xToTime(x, duration, width) {
  return width > 0 ? clamp((x / width) * duration, duration) : 0;
}

// The interval between two marks in either order, or null when it is empty.
export function interval(a, b) {
  if (a == null || b == null) return null;
  const start = Math.min(a, b);
  const end = Math.max(a, b);
  return end - start > SAME ? { start, end } : null;
}

// Place a time with snapping (to the nearest word boundary) unless free is set, in the lane.
export function place(t, { times, duration, free = false }) {
  const inside = clamp(t, duration);
  return free ? Math.round(inside * 1000) / 1000 : snap(inside, times);
}

// Keys of the kinds: gaze G, gesture H, each other kind the first letter of its name that no
// other key uses (the lane's own keys and the numbers excepted); a kind without one gets none.
const LANE_KEYS = new Set(["G", "H"]);
const RESERVED = new Set(["?", "[", "]"]);

export function kindKeys(kinds) {
  const keys = new Map();
  const used = new Set(RESERVED);
  for (const kind of kinds) {
    const fixed = { gaze: "G", gesture: "H" }[kind.name];
    if (fixed) {
      keys.set(kind.id, fixed);
      used.add(fixed);
    }
  }
  for (const kind of kinds) {
    if (keys.has(kind.id)) continue;
    const letter = [...kind.name.toUpperCase()].find(
      (c) => /[A-Z]/.test(c) && !used.has(c) && !LANE_KEYS.has(c),
    );
    if (letter) {
      keys.set(kind.id, letter);
      used.add(letter);
    }
  }
  return keys;
}

// One row per kind in the kinds' order: the row a cue of kindId is drawn in.
export function rowOf(kindId, kinds) {
  const index = kinds.findIndex((k) => k.id === kindId);
  return index < 0 ? 0 : index;
}

// A time as the lane says it: seconds with two decimals.
export function formatTime(t) {
  return `${t.toFixed(2)} s`;
}
