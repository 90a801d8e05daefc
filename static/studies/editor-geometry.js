// Pure geometry of the hotspot editor, in normalised 0..1 image coordinates.

export const clamp = (value, low = 0, high = 1) => Math.min(high, Math.max(low, value));

export const round = (value) => Math.round(value * 1e6) / 1e6;

export function clampPoint([x, y]) {
  return [round(clamp(x)), round(clamp(y))];
}

// The rectangle spanned by two corners, clockwise from the top left.
export function rectangle([x1, y1], [x2, y2]) {
  const [left, right] = [Math.min(x1, x2), Math.max(x1, x2)];
  const [top, bottom] = [Math.min(y1, y2), Math.max(y1, y2)];
  return [[left, top], [right, top], [right, bottom], [left, bottom]].map(clampPoint);
}

// Move every point by (dx, dy), held back so that no point leaves the image.
export function translate(polygon, dx, dy) {
  const xs = polygon.map((p) => p[0]);
  const ys = polygon.map((p) => p[1]);
  const sx = clamp(dx, -Math.min(...xs), 1 - Math.max(...xs));
  const sy = clamp(dy, -Math.min(...ys), 1 - Math.max(...ys));
  return polygon.map(([x, y]) => clampPoint([x + sx, y + sy]));
}

// The point of segment ab nearest to p, and its squared distance, in the given pixel scale.
export function projectOnSegment(p, a, b, sx = 1, sy = 1) {
  const [ax, ay, bx, by, px, py] = [a[0] * sx, a[1] * sy, b[0] * sx, b[1] * sy, p[0] * sx, p[1] * sy];
  const dx = bx - ax;
  const dy = by - ay;
  const length = dx * dx + dy * dy;
  const t = length === 0 ? 0 : clamp(((px - ax) * dx + (py - ay) * dy) / length);
  const qx = ax + t * dx;
  const qy = ay + t * dy;
  return { point: [qx / sx, qy / sy], distance2: (px - qx) ** 2 + (py - qy) ** 2 };
}

// The edge of polygon nearest to p: the index of its first vertex, the point on it, its distance.
export function nearestEdge(polygon, p, sx = 1, sy = 1) {
  let best = null;
  polygon.forEach((a, index) => {
    const b = polygon[(index + 1) % polygon.length];
    const found = projectOnSegment(p, a, b, sx, sy);
    if (!best || found.distance2 < best.distance2) best = { index, ...found };
  });
  return best;
}

export function insertVertex(polygon, edgeIndex, point) {
  const copy = polygon.map((p) => [...p]);
  copy.splice(edgeIndex + 1, 0, clampPoint(point));
  return copy;
}

export function removeVertex(polygon, index) {
  if (polygon.length <= 3) return polygon;
  return polygon.filter((_, i) => i !== index);
}

export function midpoint(a, b) {
  return clampPoint([(a[0] + b[0]) / 2, (a[1] + b[1]) / 2]);
}

// Read "x, y" in percent of the image (0..100) as one normalised point, or throw with a reason.
export function parsePoint(text) {
  const parts = text.trim().replace(/%/g, "").split(/[\s,]+/).filter(Boolean);
  if (parts.length !== 2) throw new Error(`"${text}" is not "x, y": give two numbers in percent`);
  const values = parts.map(Number);
  if (values.some((v) => !Number.isFinite(v))) throw new Error(`"${text}" holds something that is not a number`);
  if (values.some((v) => v < 0 || v > 100)) throw new Error(`"${text}" lies outside the image: use 0 to 100 %`);
  return values.map((v) => round(v / 100));
}

// Read a polygon typed as "x1, y1; x2, y2; ..." (or one point a line) in percent.
export function parsePolygon(text) {
  const points = text.split(/[;\n]+/).map((s) => s.trim()).filter(Boolean).map(parsePoint);
  if (points.length < 3) throw new Error(`a polygon needs at least 3 points, this has ${points.length}`);
  return points;
}

export const percent = ([x, y]) => `${round(x * 100).toFixed(1)}, ${round(y * 100).toFixed(1)}`;

// The overlap of screen rectangles ({ left, top, right, bottom }); empty when right <= left.
export function intersect(...rects) {
  return {
    left: Math.max(...rects.map((r) => r.left)),
    top: Math.max(...rects.map((r) => r.top)),
    right: Math.min(...rects.map((r) => r.right)),
    bottom: Math.min(...rects.map((r) => r.bottom)),
  };
}

export const contains = (rect, x, y) => x >= rect.left && x <= rect.right && y >= rect.top && y <= rect.bottom;

// The largest size of a width x height picture inside a room, in whole pixels.
export function fitSize(roomWidth, roomHeight, width, height) {
  const scale = Math.min(roomWidth / width, roomHeight / height);
  return [Math.floor(width * scale), Math.floor(height * scale)];
}
