// Span arithmetic of the annotation page: offsets, word snapping and underline segments.
// Offsets here are the page's, in UTF-16 code units; offsets.js converts them for the server.

// A word's characters: letters with their combining marks (e and U+0301 are one é), digits,
// apostrophes and hyphens.
const WORD_CHARACTER = "[\\p{L}\\p{M}\\p{N}'’-]";
const WORD = new RegExp(WORD_CHARACTER, "u");
export const WORDS = new RegExp(`${WORD_CHARACTER}+`, "gu");

// Widen [start, end) to whole words and trim the spaces and punctuation at its ends.
export function snapToWords(text, start, end) {
  let s = Math.max(0, Math.min(start, end));
  let e = Math.min(text.length, Math.max(start, end));
  while (s < e && !WORD.test(text[s])) s += 1;
  while (e > s && !WORD.test(text[e - 1])) e -= 1;
  if (s >= e) return null;
  while (s > 0 && WORD.test(text[s - 1])) s -= 1;
  while (e < text.length && WORD.test(text[e])) e += 1;
  return { start: s, end: e };
}

// Offset of (node, offset) counted in characters from the start of container's text.
export function textOffset(container, node, offset) {
  const range = document.createRange();
  range.selectNodeContents(container);
  range.setEnd(node, offset);
  return range.toString().length;
}

// Return why a new span would break the nesting rule, or "" when it may be added.
export function overlapProblem(mentions, utteranceId, start, end) {
  for (const m of mentions) {
    if (m.utterance !== utteranceId) continue;
    const overlaps = start < m.end && m.start < end;
    const nested = (m.start <= start && end <= m.end) || (start <= m.start && m.end <= end);
    if (overlaps && !nested) return `The selection crosses “${m.text}”; spans may nest but not cross.`;
  }
  return "";
}

// Cut text at every mention boundary; each segment lists the mentions covering it.
export function segments(text, mentions) {
  const cuts = new Set([0, text.length]);
  for (const m of mentions) { cuts.add(m.start); cuts.add(m.end); }
  const points = [...cuts].filter((p) => p >= 0 && p <= text.length).sort((a, b) => a - b);
  const result = [];
  for (let i = 0; i < points.length - 1; i += 1) {
    const start = points[i];
    const end = points[i + 1];
    const covering = mentions
      .filter((m) => m.start <= start && end <= m.end)
      .sort((a, b) => (b.end - b.start) - (a.end - a.start));
    result.push({ start, end, text: text.slice(start, end), mentions: covering });
  }
  return result;
}
