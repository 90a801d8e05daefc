// Offsets between the page (UTF-16 code units) and the server (code points).

import assert from "node:assert/strict";
import { test } from "node:test";

import { mentionFromServer, spanForServer, toCodePoints, toUnits } from "../../static/annotator/offsets.js";

const TEXT = "👍 put it 👍 there";

test("an emoji is two code units and one code point", () => {
  assert.equal(toCodePoints(TEXT, 2), 1);
  assert.equal(toUnits(TEXT, 1), 2);
  assert.equal(toUnits(TEXT, 0), 0);
  assert.equal(toUnits(TEXT, 999), TEXT.length);
});

test("a span goes to the server and comes back as the same characters", () => {
  const start = TEXT.indexOf("it");
  const span = spanForServer(TEXT, start, start + 2);
  assert.deepEqual(span, { start: 6, end: 8 });
  assert.equal(Array.from(TEXT).slice(span.start, span.end).join(""), "it");
  const back = mentionFromServer({ id: 3, ...span }, TEXT);
  assert.deepEqual(back, { id: 3, start, end: start + 2 });
  assert.equal(TEXT.slice(back.start, back.end), "it");
});

test("plain text has the same offsets on both sides", () => {
  assert.deepEqual(spanForServer("put it there", 4, 6), { start: 4, end: 6 });
});
