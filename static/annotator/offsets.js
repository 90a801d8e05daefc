// Offsets at the page's edge. The API, the database and the exports count code points (as
// Python's str does); the page counts UTF-16 code units (as the DOM and String.slice do), in
// which an emoji such as 👍 is two. Every offset crossing between the two goes through here:
// mentions read from the server, and the span of a mention sent to it.

// Number of code points in the first `units` UTF-16 code units of text.
export function toCodePoints(text, units) {
  return Array.from(text.slice(0, units)).length;
}

// Number of UTF-16 code units in the first `points` code points of text.
export function toUnits(text, points) {
  let units = 0;
  let seen = 0;
  for (const character of text) {
    if (seen >= points) break;
    units += character.length;
    seen += 1;
  }
  return units;
}

// A mention as the server sends it, with its offsets in the page's units.
export function mentionFromServer(mention, text) {
  return { ...mention, start: toUnits(text, mention.start), end: toUnits(text, mention.end) };
}

// The offsets of a span of the page, in the server's units.
export function spanForServer(text, start, end) {
  return { start: toCodePoints(text, start), end: toCodePoints(text, end) };
}
