// The annotation page's saving queue: in order, kept while offline, retried, never lost.

import assert from "node:assert/strict";
import { beforeEach, mock, test } from "node:test";

const stored = new Map();
globalThis.localStorage = {
  getItem: (key) => (stored.has(key) ? stored.get(key) : null),
  setItem: (key, value) => stored.set(key, String(value)),
  removeItem: (key) => stored.delete(key),
};
// Looked up at each call, so that node's mock timers stand in for the page's.
globalThis.window = {
  addEventListener() {},
  setTimeout: (...args) => globalThis.setTimeout(...args),
  clearTimeout: (...args) => globalThis.clearTimeout(...args),
};
globalThis.document = { querySelector: () => ({ value: "token" }) };

const { SaveQueue } = await import("../../static/annotator/sync.js");

const answer = (status, body) => ({ status, ok: status < 400, json: async () => body });

function queue(responses) {
  const sent = [];
  const seen = { done: [], rejected: [], statuses: [] };
  globalThis.fetch = async (url, options) => {
    sent.push({ url, ...options });
    const next = responses.shift();
    if (next instanceof Error) throw next;
    return next;
  };
  const q = new SaveQueue({
    storageKey: "queue",
    onStatus: (state) => seen.statuses.push(state),
    onDone: (op, payload) => seen.done.push([op.kind, payload]),
    onRejected: (op, message) => seen.rejected.push([op.kind, message]),
  });
  return { q, sent, seen };
}

const settle = () => new Promise((resolve) => setImmediate(resolve));

beforeEach(() => stored.clear());

test("changes go in order, a created mention's id is used by the next change", async () => {
  const { q, sent, seen } = queue([answer(201, { mention: { id: 42 } }), answer(204)]);
  q.push({ kind: "create", localId: "local-1", url: "/m/", method: "POST", body: { start: 0 } });
  q.push({ kind: "delete", id: "local-1", url: "/m/{id}/", method: "DELETE" });
  await settle();
  await settle();
  assert.deepEqual(sent.map((s) => [s.method, s.url]), [["POST", "/m/"], ["DELETE", "/m/42/"]]);
  assert.equal(sent[0].headers["X-CSRFToken"], "token");
  assert.equal(sent[0].body, JSON.stringify({ start: 0 }));
  assert.deepEqual(seen.done.map(([kind]) => kind), ["create", "delete"]);
  assert.equal(q.pending, 0);
  assert.equal(stored.has("queue"), false);
  assert.equal(seen.statuses.at(-1), "saved");
});

test("offline, a change stays stored and is sent again after the wait", async () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  try {
    const { q, sent, seen } = queue([new TypeError("offline"), answer(503), answer(201, { mention: { id: 7 } })]);
    q.push({ kind: "create", localId: "l", url: "/m/", method: "POST", body: {} });
    await settle();
    assert.equal(sent.length, 1);
    assert.equal(JSON.parse(stored.get("queue")).length, 1, "kept for a reload");
    assert.equal(seen.statuses.at(-1), "offline");
    mock.timers.tick(1000);
    await settle();
    assert.equal(sent.length, 2);
    mock.timers.tick(1999);
    await settle();
    assert.equal(sent.length, 2, "the second wait is longer");
    mock.timers.tick(1);
    await settle();
    await settle();
    assert.equal(sent.length, 3);
    assert.equal(q.pending, 0);
    assert.equal(seen.done.length, 1);
  } finally {
    mock.timers.reset();
  }
});

test("a queue left by a closed tab is read back from storage", () => {
  stored.set("queue", JSON.stringify([{ kind: "create", url: "/m/", method: "POST" }]));
  const { q } = queue([]);
  assert.equal(q.pending, 1);
});

test("a refused change is dropped with the server's words, the next one still goes", async () => {
  const { q, sent, seen } = queue([answer(400, { note: ["The note is too long."] }), answer(204)]);
  q.push({ kind: "update", id: 3, url: "/m/{id}/", method: "PATCH", body: { note: "x" } });
  q.push({ kind: "delete", id: 3, url: "/m/{id}/", method: "DELETE" });
  await settle();
  await settle();
  assert.deepEqual(seen.rejected, [["update", "The note is too long."]]);
  assert.equal(sent.length, 2);
  assert.equal(q.pending, 0);
});

test("push resolves once its item was tried, answered or waiting for its next try", async () => {
  mock.timers.enable({ apis: ["setTimeout"] });
  try {
    const { q, sent } = queue([answer(201, {}), new TypeError("offline")]);
    await q.push({ kind: "create", url: "/a/", method: "POST" });
    assert.equal(sent.length, 1);
    await q.push({ kind: "create", url: "/b/", method: "POST" });
    assert.equal(sent.length, 2);
    assert.equal(q.pending, 1, "the failed one waits for its next try");
  } finally {
    mock.timers.reset();
  }
});
