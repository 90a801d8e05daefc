// Match dropped files to the builder's targets (utterances or monologues) by name or by order:
// pure functions, no DOM, so that the rules are tested with node --test.

// The file's name without its folder and last suffix, lower case, spaces trimmed.
export function stemOf(filename) {
  const base = String(filename).split(/[\\/]/).pop().trim();
  const dot = base.lastIndexOf(".");
  return (dot > 0 ? base.slice(0, dot) : base).trim().toLowerCase();
}

const collator = new Intl.Collator("en", { numeric: true, sensitivity: "base" });

// Natural order: take2 before take10.
export function naturalCompare(a, b) {
  return collator.compare(a, b);
}

// The utterance targets of the monologues in page order: each answers to m<N>u<K> (the Nth
// monologue's Kth utterance) and <monologue-slug>-<K>.
export function utteranceTargets(monologues) {
  const targets = [];
  monologues.forEach((monologue, m) => {
    monologue.utterances.forEach((utterance, u) => {
      targets.push({
        id: utterance.id,
        label: `${monologue.slug}-${u + 1}`,
        names: [`m${m + 1}u${u + 1}`, `${monologue.slug}-${u + 1}`.toLowerCase()],
      });
    });
  });
  return targets;
}

// The monologue targets in page order: each answers to its slug and to m<N> when that is not
// another monologue's slug.
export function monologueTargets(monologues) {
  const slugs = new Set(monologues.map((m) => m.slug.toLowerCase()));
  return monologues.map((monologue, m) => {
    const names = [monologue.slug.toLowerCase()];
    const byPosition = `m${m + 1}`;
    if (!slugs.has(byPosition)) names.push(byPosition);
    return { id: monologue.id, label: monologue.slug, names };
  });
}

function nameIndex(targets) {
  const index = new Map();
  for (const target of targets) {
    for (const name of target.names) {
      if (!index.has(name)) index.set(name, new Set());
      index.get(name).add(target);
    }
  }
  return index;
}

// Match files ({name}) to targets ({id, label, names}). Returns one row per file, in natural
// order of the names: {file, target, how: "name" | "order" | null, problem}. A file is matched
// by its name; when no file's name matches any target and there are exactly as many files as
// targets, by order. Whatever cannot be matched for certain keeps target null and says why.
export function matchFiles(files, targets) {
  const sorted = [...files].sort((a, b) => naturalCompare(a.name, b.name));
  const index = nameIndex(targets);
  const rows = sorted.map((file) => {
    const found = index.get(stemOf(file.name));
    if (!found) return { file, target: null, how: null, problem: "" };
    if (found.size > 1) {
      const labels = [...found].map((t) => t.label).join(" and ");
      return { file, target: null, how: null, problem: `its name fits ${labels}` };
    }
    return { file, target: [...found][0], how: "name", problem: "" };
  });
  const byName = rows.some((row) => row.target || row.problem);
  if (!byName) {
    if (files.length && files.length === targets.length) {
      return rows.map((row, i) => ({ ...row, target: targets[i], how: "order" }));
    }
    const problem = `no name fits, and ${files.length} file${files.length === 1 ? "" : "s"} for ${targets.length} place${targets.length === 1 ? "" : "s"} cannot be matched by order`;
    return rows.map((row) => ({ ...row, problem }));
  }
  const claims = new Map();
  for (const row of rows) {
    if (row.target) claims.set(row.target, (claims.get(row.target) || 0) + 1);
  }
  return rows.map((row) => {
    if (!row.target) {
      return { ...row, problem: row.problem || "its name fits no place on this page" };
    }
    if (claims.get(row.target) > 1) {
      return { ...row, target: null, how: null, problem: `another file's name also fits ${row.target.label}` };
    }
    return row;
  });
}

// The targets no row was matched to, in their order.
export function unmatchedTargets(rows, targets) {
  const taken = new Set(rows.filter((row) => row.target).map((row) => row.target));
  return targets.filter((target) => !taken.has(target));
}
