// The hotspot editor's geometry in normalised image coordinates.

import assert from "node:assert/strict";
import { test } from "node:test";

import {
  clampPoint,
  contains,
  fitSize,
  insertVertex,
  intersect,
  midpoint,
  nearestEdge,
  parsePoint,
  parsePolygon,
  percent,
  rectangle,
  removeVertex,
  translate,
} from "../../static/studies/editor-geometry.js";

const SQUARE = [[0.2, 0.2], [0.4, 0.2], [0.4, 0.4], [0.2, 0.4]];

test("a rectangle runs clockwise from its top left and stays inside the image", () => {
  assert.deepEqual(rectangle([0.5, 0.6], [0.1, -0.2]), [[0.1, 0], [0.5, 0], [0.5, 0.6], [0.1, 0.6]]);
  assert.deepEqual(clampPoint([1.5, 0.1234567]), [1, 0.123457]);
});

test("a moved shape is held back at the image's edge without changing its form", () => {
  assert.deepEqual(translate(SQUARE, 0.7, 0), [[0.8, 0.2], [1, 0.2], [1, 0.4], [0.8, 0.4]]);
  assert.deepEqual(translate(SQUARE, -0.1, 0.1), [[0.1, 0.3], [0.3, 0.3], [0.3, 0.5], [0.1, 0.5]]);
});

test("the nearest edge is found in pixels, and a vertex goes in after its first point", () => {
  const edge = nearestEdge(SQUARE, [0.3, 0.19]);
  assert.equal(edge.index, 0);
  assert.deepEqual(edge.point.map((v) => Math.round(v * 1e9) / 1e9), [0.3, 0.2]);
  // Inside, 0.01 from the left edge and 0.05 from the top: the left edge is nearer, unless the
  // picture is ten times wider than high, when 0.01 in x is 0.1 in pixels.
  assert.equal(nearestEdge(SQUARE, [0.21, 0.25]).index, 3);
  assert.equal(nearestEdge(SQUARE, [0.21, 0.25], 10, 1).index, 0);
  assert.deepEqual(insertVertex(SQUARE, 0, [0.3, 0.1]), [[0.2, 0.2], [0.3, 0.1], [0.4, 0.2], [0.4, 0.4], [0.2, 0.4]]);
  assert.deepEqual(midpoint([0, 0], [0.5, 1]), [0.25, 0.5]);
});

test("a triangle keeps its three points", () => {
  const triangle = SQUARE.slice(0, 3);
  assert.equal(removeVertex(triangle, 1), triangle);
  assert.deepEqual(removeVertex(SQUARE, 1), [[0.2, 0.2], [0.4, 0.4], [0.2, 0.4]]);
});

test("typed points are read in percent, and bad ones are refused with the reason", () => {
  assert.deepEqual(parsePoint(" 12.5%, 50 "), [0.125, 0.5]);
  assert.throws(() => parsePoint("12"), /is not "x, y"/);
  assert.throws(() => parsePoint("a, 3"), /not a number/);
  assert.throws(() => parsePoint("120, 3"), /outside the image/);
  assert.deepEqual(parsePolygon("10, 10; 20, 10\n20, 20"), [[0.1, 0.1], [0.2, 0.1], [0.2, 0.2]]);
  assert.throws(() => parsePolygon("10, 10; 20, 10"), /at least 3 points, this has 2/);
  assert.equal(percent([0.125, 0.5]), "12.5, 50.0");
});

test("screen rectangles intersect, contain points, and a picture fits its room", () => {
  const overlap = intersect({ left: 0, top: 0, right: 10, bottom: 10 }, { left: 5, top: -5, right: 20, bottom: 8 });
  assert.deepEqual(overlap, { left: 5, top: 0, right: 10, bottom: 8 });
  assert.ok(contains(overlap, 5, 8) && !contains(overlap, 4, 1));
  assert.deepEqual(fitSize(1000, 500, 1600, 1200), [666, 500]);
});
