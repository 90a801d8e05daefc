// The cue lane's arithmetic: snapping to word boundaries, time and position, kinds' keys.

import assert from "node:assert/strict";
import { test } from "node:test";

import {
  interval,
  kindKeys,
  place,
  rowOf,
  snap,
  snapTimes,
  stepBoundary,
  timeToX,
  xToTime,
} from "../../static/cues/cue-geometry.js";

const UTTERANCES = [
  { words: [{ start: 0.3, end: 0.55 }, { start: 0.55, end: 0.8 }] },
  { words: [{ start: null, end: null }, { start: 1.4, end: 1.9 }] },
];
const TIMES = snapTimes(UTTERANCES, 2.5);

test("the boundaries are 0, each word's edges once and the recording's end", () => {
  assert.deepEqual(TIMES, [0, 0.3, 0.55, 0.8, 1.4, 1.9, 2.5]);
});

test("a time snaps to the nearest boundary, the earlier of two as near", () => {
  assert.equal(snap(0.5, TIMES), 0.55);
  assert.equal(snap(0.42, TIMES), 0.3);
  assert.equal(snap(0.425, TIMES), 0.3); // 0.125 from both: the earlier
  assert.equal(snap(1.0, TIMES), 0.8);
  assert.equal(snap(-1, TIMES), 0);
  assert.equal(snap(9, TIMES), 2.5);
  assert.equal(snap(0.7, []), 0.7);
});

test("placing snaps unless free, and stays inside the recording", () => {
  const options = { times: TIMES, duration: 2.5 };
  assert.equal(place(0.5, options), 0.55);
  assert.equal(place(0.5123, { ...options, free: true }), 0.512);
  assert.equal(place(3, { ...options, free: true }), 2.5);
  assert.equal(place(-0.2, options), 0);
});

test("stepping goes to the next or previous boundary", () => {
  assert.equal(stepBoundary(0.3, TIMES, 1), 0.55);
  assert.equal(stepBoundary(0.4, TIMES, -1), 0.3);
  assert.equal(stepBoundary(2.5, TIMES, 1), 2.5);
  assert.equal(stepBoundary(0, TIMES, -1), 0);
});

test("time and position convert both ways", () => {
  assert.equal(timeToX(1.25, 2.5, 500), 250);
  assert.equal(xToTime(250, 2.5, 500), 1.25);
  assert.equal(xToTime(600, 2.5, 500), 2.5);
  assert.equal(xToTime(10, 2.5, 0), 0);
});

test("an interval is ordered and never empty", () => {
  assert.deepEqual(interval(1.4, 0.3), { start: 0.3, end: 1.4 });
  assert.equal(interval(0.3, 0.3), null);
  assert.equal(interval(null, 0.3), null);
});

test("gaze is G, gesture H, a study's own kind its first free letter", () => {
  const kinds = [
    { id: 1, name: "gaze" },
    { id: 2, name: "gesture" },
    { id: 3, name: "holds up" },
    { id: 4, name: "hog" },
  ];
  const keys = kindKeys(kinds);
  assert.equal(keys.get(1), "G");
  assert.equal(keys.get(2), "H");
  assert.equal(keys.get(3), "O");
  assert.equal(keys.has(4), false); // h, o and g are all taken
  assert.equal(rowOf(3, kinds), 2);
  assert.equal(rowOf(99, kinds), 0);
});
