// Word timing: the word playing at a time, a boundary's limits, what plays around it.

import assert from "node:assert/strict";
import { test } from "node:test";

import {
  aroundBoundary,
  boundaries,
  boundaryEdge,
  boundaryLimits,
  clampBoundary,
  formatSeconds,
  timedWords,
  wordAt,
} from "../../static/media/timing.js";

const WORDS = [
  { start: 0.2, end: 0.5 },
  { start: 0.5, end: 0.9 },
  { start: 1.4, end: 1.8 }, // a pause before it: an utterance boundary
  { start: 1.8, end: 2.0 },
];

test("the word playing is the one whose start <= t < end", () => {
  assert.equal(wordAt(WORDS, 0.0), -1);
  assert.equal(wordAt(WORDS, 0.2), 0);
  assert.equal(wordAt(WORDS, 0.49), 0);
  assert.equal(wordAt(WORDS, 0.5), 1); // a shared boundary belongs to the later word
  assert.equal(wordAt(WORDS, 1.0), -1); // in the pause
  assert.equal(wordAt(WORDS, 1.99), 3);
  assert.equal(wordAt(WORDS, 2.0), -1);
  assert.equal(wordAt([], 1), -1);
});

test("untimed words are passed over", () => {
  const words = [{ start: 0, end: 1 }, { start: null, end: null }, { start: 2, end: 3 }];
  assert.equal(wordAt(words, 2.5), 2);
  assert.equal(wordAt(words, 1.5), -1);
});

test("timed words keep their utterance and skip the untimed", () => {
  const words = timedWords([
    { id: 7, words: [{ id: 1, start: 0, end: 1 }, { id: 2, start: null, end: null }] },
    { id: 8, words: [{ id: 3, start: 1, end: 2 }] },
  ]);
  assert.deepEqual(
    words.map((w) => [w.id, w.utterance]),
    [[1, 7], [3, 8]],
  );
});

test("touching words share one boundary; a pause makes two", () => {
  assert.deepEqual(boundaries(WORDS), [
    { time: 0.2, left: null, right: 0 },
    { time: 0.5, left: 0, right: 1 },
    { time: 0.9, left: 1, right: null },
    { time: 1.4, left: null, right: 2 },
    { time: 1.8, left: 2, right: 3 },
    { time: 2.0, left: 3, right: null },
  ]);
});

test("a boundary moves within the words beside it and the recording", () => {
  const [first, shared, pauseStart, pauseEnd, , last] = boundaries(WORDS);
  assert.deepEqual(boundaryLimits(WORDS, first, 3), [0, 0.5]);
  assert.deepEqual(boundaryLimits(WORDS, shared, 3), [0.2, 0.9]);
  assert.deepEqual(boundaryLimits(WORDS, pauseStart, 3), [0.5, 1.4]);
  assert.deepEqual(boundaryLimits(WORDS, pauseEnd, 3), [0.9, 1.8]);
  assert.deepEqual(boundaryLimits(WORDS, last, 3), [1.8, 3]);
  assert.equal(clampBoundary(0.1, [0.9, 1.8]), 0.9);
  assert.equal(clampBoundary(2.5, [0.9, 1.8]), 1.8);
  assert.equal(clampBoundary(1.23456, [0.9, 1.8]), 1.235);
});

test("around a boundary plays the word before it and the word after it", () => {
  const [first, shared, pauseStart, pauseEnd, , last] = boundaries(WORDS);
  assert.deepEqual(aroundBoundary(WORDS, shared), [0.2, 0.9]);
  assert.deepEqual(aroundBoundary(WORDS, pauseStart), [0.5, 1.8]);
  assert.deepEqual(aroundBoundary(WORDS, pauseEnd), [0.5, 1.8]);
  assert.deepEqual(aroundBoundary(WORDS, first), [0.2, 0.5]);
  assert.deepEqual(aroundBoundary(WORDS, last), [1.8, 2.0]);
});

test("the server is told the word ending at a boundary, else the one starting there", () => {
  const words = WORDS.map((w, i) => ({ ...w, id: 10 + i }));
  const [first, shared, , pauseEnd] = boundaries(words);
  assert.deepEqual(boundaryEdge(words, first), { word: 10, edge: "start" });
  assert.deepEqual(boundaryEdge(words, shared), { word: 10, edge: "end" });
  assert.deepEqual(boundaryEdge(words, pauseEnd), { word: 12, edge: "start" });
});

test("times show to the millisecond", () => {
  assert.equal(formatSeconds(1.2), "1.200 s");
});
