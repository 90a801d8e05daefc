// Span arithmetic of the annotation page: word snapping, the nesting rule, underline segments.

import assert from "node:assert/strict";
import { test } from "node:test";

import { overlapProblem, segments, snapToWords, WORDS } from "../../static/annotator/spans.js";

const TEXT = "Take the tube, and put it in the box.";

test("a selection widens to whole words and drops the spaces and punctuation at its ends", () => {
  assert.deepEqual(snapToWords(TEXT, 6, 11), { start: 5, end: 13 }); // "he tu" -> "the tube"
  assert.deepEqual(snapToWords(TEXT, 13, 3), { start: 0, end: 13 }); // backwards, from inside "Take"
  assert.deepEqual(snapToWords(TEXT, 15, 4), { start: 5, end: 13 }); // ", " and the space trimmed
  assert.equal(snapToWords(TEXT, 13, 15), null); // only ", "
  assert.deepEqual(snapToWords(TEXT, -5, 3), { start: 0, end: 4 });
});

test("a word keeps its combining marks, apostrophes and hyphens", () => {
  const text = "the cafe\u0301's lid-less mug";
  assert.deepEqual(snapToWords(text, 5, 6), { start: 4, end: 11 });
  assert.deepEqual(snapToWords(text, 13, 14), { start: 12, end: 20 });
  assert.deepEqual(text.match(WORDS), ["the", "cafe\u0301's", "lid-less", "mug"]);
});

test("spans may nest but not cross", () => {
  const mentions = [{ utterance: 1, start: 5, end: 13, text: "the tube" }];
  assert.equal(overlapProblem(mentions, 1, 9, 13), "");
  assert.equal(overlapProblem(mentions, 1, 0, 13), "");
  assert.equal(overlapProblem(mentions, 1, 9, 18), "The selection crosses “the tube”; spans may nest but not cross.");
  assert.equal(overlapProblem(mentions, 2, 9, 18), "");
});

test("the text is cut at every boundary, each piece listing its mentions longest first", () => {
  const outer = { start: 19, end: 25 };
  const inner = { start: 23, end: 25 };
  const pieces = segments(TEXT, [inner, outer]);
  assert.equal(pieces.map((p) => p.text).join(""), TEXT);
  assert.deepEqual(
    pieces.map((p) => [p.text, p.mentions.length]),
    [["Take the tube, and ", 0], ["put ", 1], ["it", 2], [" in the box.", 0]],
  );
  assert.deepEqual(pieces[2].mentions, [outer, inner]);
});
