// The builder's rules for matching dropped files to utterances and monologues.

import assert from "node:assert/strict";
import { test } from "node:test";

import {
  matchFiles,
  monologueTargets,
  naturalCompare,
  stemOf,
  unmatchedTargets,
  utteranceTargets,
} from "../../static/media/file-match.js";

const MONOLOGUES = [
  { id: 10, slug: "m1", utterances: [{ id: 101 }, { id: 102 }] },
  { id: 20, slug: "intro", utterances: [{ id: 201 }] },
];

const files = (...names) => names.map((name) => ({ name }));
const matched = (rows) => rows.map((r) => [r.file.name, r.target?.id ?? null, r.how]);

test("a stem drops the folder, the last suffix, spaces and case", () => {
  assert.equal(stemOf("takes/M1U2.Take.OGG"), "m1u2.take");
  assert.equal(stemOf(" m1-1.wav "), "m1-1");
  assert.equal(stemOf(".hidden"), ".hidden");
  assert.equal(stemOf("C:\\audio\\intro-1.mp3"), "intro-1");
});

test("names sort naturally", () => {
  assert.deepEqual(["u10", "u2", "u1"].sort(naturalCompare), ["u1", "u2", "u10"]);
});

test("utterances answer to m<N>u<K> by position and <slug>-<K>", () => {
  const targets = utteranceTargets(MONOLOGUES);
  assert.deepEqual(
    targets.map((t) => t.names),
    [["m1u1", "m1-1"], ["m1u2", "m1-2"], ["m2u1", "intro-1"]],
  );
  const rows = matchFiles(files("m2u1.ogg", "M1-2.wav", "m1u1.mp3"), targets);
  assert.deepEqual(matched(rows), [
    ["M1-2.wav", 102, "name"],
    ["m1u1.mp3", 101, "name"],
    ["m2u1.ogg", 201, "name"],
  ]);
  assert.ok(rows.every((r) => r.problem === ""));
});

test("a file whose name fits nothing is listed, never guessed", () => {
  const targets = utteranceTargets(MONOLOGUES);
  const rows = matchFiles(files("m1u1.ogg", "m3u1.ogg", "notes.txt"), targets);
  assert.deepEqual(matched(rows), [
    ["m1u1.ogg", 101, "name"],
    ["m3u1.ogg", null, null],
    ["notes.txt", null, null],
  ]);
  assert.equal(rows[1].problem, "its name fits no place on this page");
  assert.deepEqual(
    unmatchedTargets(rows, targets).map((t) => t.id),
    [102, 201],
  );
});

test("two files for one utterance are both refused", () => {
  const rows = matchFiles(files("m1u1.ogg", "m1-1.wav", "m1u2.ogg"), utteranceTargets(MONOLOGUES));
  assert.deepEqual(matched(rows), [
    ["m1-1.wav", null, null],
    ["m1u1.ogg", null, null],
    ["m1u2.ogg", 102, "name"],
  ]);
  assert.equal(rows[0].problem, "another file's name also fits m1-1");
});

test("a name that fits two places is refused and says which", () => {
  // A monologue slugged "m2u1" makes "m2u1-1" its first utterance, while m2u1 is by position.
  const monologues = [
    { id: 1, slug: "a", utterances: [{ id: 11 }] },
    { id: 2, slug: "m1u1", utterances: [{ id: 21 }] },
  ];
  const targets = utteranceTargets(monologues);
  targets[1].names.push("m1u1"); // the same name for two targets
  const rows = matchFiles(files("m1u1.ogg"), targets);
  assert.equal(rows[0].target, null);
  assert.equal(rows[0].problem, "its name fits a-1 and m1u1-1");
});

test("without a fitting name, as many files as places match by natural order", () => {
  const targets = utteranceTargets(MONOLOGUES);
  const rows = matchFiles(files("take10.wav", "take2.wav", "take1.wav"), targets);
  assert.deepEqual(matched(rows), [
    ["take1.wav", 101, "order"],
    ["take2.wav", 102, "order"],
    ["take10.wav", 201, "order"],
  ]);
});

test("without a fitting name, a different count matches nothing", () => {
  const rows = matchFiles(files("a.wav", "b.wav"), utteranceTargets(MONOLOGUES));
  assert.ok(rows.every((r) => r.target === null));
  assert.equal(
    rows[0].problem,
    "no name fits, and 2 files for 3 places cannot be matched by order",
  );
});

test("one name that fits turns order matching off for the rest", () => {
  const rows = matchFiles(files("m1u1.wav", "b.wav", "c.wav"), utteranceTargets(MONOLOGUES));
  assert.deepEqual(matched(rows), [
    ["b.wav", null, null],
    ["c.wav", null, null],
    ["m1u1.wav", 101, "name"],
  ]);
});

test("monologues answer to their slug, and to m<N> unless another monologue has that slug", () => {
  const targets = monologueTargets(MONOLOGUES);
  assert.deepEqual(
    targets.map((t) => t.names),
    [["m1"], ["intro", "m2"]],
  );
  const swapped = monologueTargets([
    { id: 1, slug: "m2", utterances: [] },
    { id: 2, slug: "m1", utterances: [] },
  ]);
  // m1 is the second monologue's slug: the name means that one, never the first by position.
  assert.deepEqual(
    swapped.map((t) => t.names),
    [["m2"], ["m1"]],
  );
  const rows = matchFiles(files("Intro.mp4", "m1.webm"), targets);
  assert.deepEqual(matched(rows), [
    ["Intro.mp4", 20, "name"],
    ["m1.webm", 10, "name"],
  ]);
});

test("no files match nothing", () => {
  assert.deepEqual(matchFiles([], utteranceTargets(MONOLOGUES)), []);
});
