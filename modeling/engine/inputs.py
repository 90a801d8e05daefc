"""Parsing and validation of the two engine input tables, linguistic and responses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .cues import CUE_STATUSES
from .flags import CELL_FALSE_TEXTS, CELL_TRUE_TEXTS
from .forms import FORMS, FORMS_COLUMNS
from .problems import Problems
from .statuses import LINGUISTIC_STATUSES

KEY_COLUMNS = ("monologue", "utterance", "object")
LINGUISTIC_COLUMNS = (*KEY_COLUMNS, *LINGUISTIC_STATUSES)
RESPONSES_COLUMNS = ("participant", "monologue", "prefix", "q1", "q2", "attention_passed")
SUM_TOLERANCE = 1e-6


def parse_flag(value: object) -> bool | None:
    """Return a true/false cell (text, number or bool) as a bool, or None if it is neither."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    text = "" if value is None else str(value).strip().lower()
    # The engine's writers write "true"/"false"; what they read is the texts of .flags.
    return True if text in CELL_TRUE_TEXTS else False if text in CELL_FALSE_TEXTS else None


class InputError(Problems):
    """Raised when input tables are invalid; ``problems`` holds one "FILE:LINE: fault" each."""


@dataclass(frozen=True)
class LinguisticTable:
    """The linguistic table as arrays: ``p_l[m, t, o]`` = (pN, pM, pT), zero-padded."""

    monologues: tuple[str, ...]
    objects: tuple[str, ...]
    lengths: np.ndarray
    p_l: np.ndarray


@dataclass(frozen=True)
class ResponseTable:
    """Crowd responses as arrays; object and monologue indices refer to a LinguisticTable."""

    participants: np.ndarray
    monologue: np.ndarray
    prefix: np.ndarray
    q1: np.ndarray
    q2_row: np.ndarray
    q2_object: np.ndarray
    attention_passed: np.ndarray


def row_lines(frame: pd.DataFrame) -> np.ndarray:
    """Return the file line of each row: the index named "line" if present, else position + 2."""
    if frame.index.name == "line":
        return frame.index.to_numpy(dtype=np.int64)
    return np.arange(len(frame)) + 2


def _factor(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (codes, stripped text of each code) with missing values coded as the last entry "".

    Work is done once per distinct value, which keeps million-row columns fast.
    """
    codes, uniques = pd.factorize(values, use_na_sentinel=True)
    text = np.asarray([str(u).strip() for u in uniques] + [""], dtype=object)
    return codes, text


def _lookup(series: pd.Series, categories: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Return (index into categories or -1, stripped text) for each value of a column."""
    codes, text = _factor(series.to_numpy(dtype=object))
    index = pd.Index(categories, dtype=object).get_indexer(text)
    return index[codes], text[codes]


def _text(series: pd.Series) -> np.ndarray:
    """Return a column as stripped strings, missing values as ""."""
    codes, text = _factor(series.to_numpy(dtype=object))
    return text[codes]


def _missing_columns(frame: pd.DataFrame, required: tuple[str, ...], source: str) -> list[str]:
    missing = [c for c in required if c not in frame.columns]
    return [f"{source}:1: missing column {c!r}" for c in missing]


def _integers(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (integer values, ok mask) for text or numbers that must be whole numbers."""
    codes, uniques = pd.factorize(np.asarray(values, dtype=object), use_na_sentinel=True)
    numbers = pd.to_numeric(pd.Series(uniques, dtype=object), errors="coerce").to_numpy(float)
    numbers = np.append(numbers, np.nan)[codes]
    ok = np.isfinite(numbers) & (numbers == np.round(numbers))
    # Clipped, so a huge whole number stays out of any range instead of wrapping around.
    return np.clip(np.where(ok, numbers, 0), -(2**62), 2**62).astype(np.int64), ok


def _numbers(raw: np.ndarray) -> np.ndarray:
    """Return text cells as floats (NaN where not a number), as every reader of the engine does."""
    return pd.to_numeric(pd.Series(raw, dtype=object), errors="coerce").to_numpy(float)


def parse_linguistic(
    frame: pd.DataFrame, source: str = "linguistic.csv"
) -> tuple[LinguisticTable | None, list[str]]:
    """Check a linguistic table (docs/design.md "File formats") and turn it into arrays.

    Returns
    -------
    (table, problems)
        ``table`` is None whenever ``problems`` is not empty.
    """
    table, problems, _ = _complete_table(frame, source, LINGUISTIC_STATUSES)
    return table, problems


def _complete_table(
    frame: pd.DataFrame, source: str, columns: tuple[str, ...]
) -> tuple[LinguisticTable | None, list[str], pd.Series | None]:
    """Check a complete monologue x utterance x object table of distributions over columns.

    Returns the table (its ``p_l`` holding the distributions), the problems and each
    monologue's first line (None with the table whenever there are problems).
    """
    problems = _missing_columns(frame, (*KEY_COLUMNS, *columns), source)
    if problems:
        return None, problems, None
    if len(frame) == 0:
        return None, [f"{source}:2: no data rows"], None
    lines = row_lines(frame)
    monologue = _text(frame["monologue"])
    obj = _text(frame["object"])
    utterance, utterance_ok = _integers(_text(frame["utterance"]))
    utterance_ok &= utterance >= 1
    row_ok = utterance_ok.copy()
    for i in np.flatnonzero(monologue == ""):
        problems.append(f"{source}:{lines[i]}: empty monologue")
    for i in np.flatnonzero(obj == ""):
        problems.append(f"{source}:{lines[i]}: empty object")
    raw_utterance = _text(frame["utterance"])
    for i in np.flatnonzero(~utterance_ok):
        problems.append(
            f"{source}:{lines[i]}: utterance {raw_utterance[i]!r} is not a positive integer"
        )
    probabilities = np.zeros((len(frame), len(columns)))
    for k, status in enumerate(columns):
        raw = _text(frame[status])
        numbers = _numbers(raw)
        bad = ~np.isfinite(numbers)
        for i in np.flatnonzero(bad):
            problems.append(f"{source}:{lines[i]}: {status} {raw[i]!r} is not a number")
        negative = ~bad & (numbers < 0)
        for i in np.flatnonzero(negative):
            problems.append(f"{source}:{lines[i]}: {status} {raw[i]!r} is negative")
        row_ok &= ~bad & ~negative
        probabilities[:, k] = np.where(bad, 0.0, numbers)
    totals = probabilities.sum(axis=1)
    off = row_ok & (np.abs(totals - 1.0) > SUM_TOLERANCE)
    for i in np.flatnonzero(off):
        problems.append(
            f"{source}:{lines[i]}: {' + '.join(columns)} = {totals[i]:.9g}, not 1 "
            f"(within {SUM_TOLERANCE:g})"
        )
    row_ok &= (monologue != "") & (obj != "")
    if problems:
        return None, sorted(problems, key=line_order), None

    keys = pd.DataFrame({"monologue": monologue, "utterance": utterance, "object": obj})
    duplicated = keys.duplicated(keep="first").to_numpy()
    if duplicated.any():
        first = keys.reset_index().groupby(["monologue", "utterance", "object"])["index"].first()
        for i in np.flatnonzero(duplicated):
            key = (monologue[i], utterance[i], obj[i])
            problems.append(
                f"{source}:{lines[i]}: duplicate row for monologue {key[0]!r} utterance "
                f"{key[1]} object {key[2]!r} (first on line {lines[first[key]]})"
            )
        return None, problems, None

    monologues = tuple(sorted(set(monologue)))
    objects = tuple(sorted(set(obj)))
    first_line = keys.assign(line=lines).groupby(["monologue", "utterance"])["line"].min()
    lengths = np.zeros(len(monologues), dtype=np.int64)
    for m_index, name in enumerate(monologues):
        present = sorted(first_line.loc[name].index)
        lengths[m_index] = present[-1]
        gaps = sorted(set(range(1, present[-1] + 1)) - set(present))
        if gaps:
            problems.append(
                f"{source}:{first_line.loc[(name, present[0])]}: monologue {name!r} has no rows "
                f"for utterance(s) {', '.join(map(str, gaps))} (utterances must run 1..T "
                "without gaps)"
            )
    per_cell = keys.groupby(["monologue", "utterance"])["object"].agg(frozenset)
    for (name, t), seen in per_cell.items():
        absent = sorted(set(objects) - seen)
        if absent:
            shown = ", ".join(repr(a) for a in absent)
            problems.append(
                f"{source}:{first_line.loc[(name, t)]}: monologue {name!r} utterance {t} has no "
                f"row for object(s) {shown} (the table must list every object in every utterance)"
            )
    if problems:
        return None, problems, None

    m_index = pd.Index(monologues, dtype=object).get_indexer(monologue)
    o_index = pd.Index(objects, dtype=object).get_indexer(obj)
    values = np.zeros((len(monologues), int(lengths.max()), len(objects), len(columns)))
    values[m_index, utterance - 1, o_index] = probabilities / totals[:, None]
    first_rows = first_line.groupby(level=0).min()
    return LinguisticTable(monologues, objects, lengths, values), [], first_rows


def parse_cues(
    frame: pd.DataFrame, linguistic: LinguisticTable, source: str = "cues.csv"
) -> tuple[np.ndarray | None, list[str]]:
    """Check a cues table (protocol step 22) against a parsed linguistic table.

    The table must be complete like linguistic.csv and cover exactly its monologues, steps and
    objects.

    Returns
    -------
    (p_c, problems)
        ``p_c[m, t, o]`` = (p_none, p_gaze, p_gesture), zero-padded like ``linguistic.p_l``;
        None whenever ``problems`` is not empty.
    """
    table, problems, first_lines = _complete_table(frame, source, CUE_STATUSES)
    if table is None:
        return None, problems
    known = set(linguistic.monologues)
    for name in table.monologues:
        if name not in known:
            problems.append(f"{source}:{first_lines[name]}: unknown monologue {name!r}")
    for name in sorted(known - set(table.monologues)):
        problems.append(
            f"{source}:2: no rows for monologue {name!r} (the table must list every monologue "
            "of the linguistic table)"
        )
    objects = set(linguistic.objects)
    if set(table.objects) != objects:
        unknown = ", ".join(repr(o) for o in sorted(set(table.objects) - objects))
        absent = ", ".join(repr(o) for o in sorted(objects - set(table.objects)))
        if unknown:
            problems.append(f"{source}:2: unknown object(s) {unknown}")
        if absent:
            problems.append(
                f"{source}:2: no rows for object(s) {absent} (the table must list every object "
                "of the linguistic table)"
            )
    lengths = dict(zip(linguistic.monologues, linguistic.lengths.tolist(), strict=True))
    for name, length in zip(table.monologues, table.lengths.tolist(), strict=True):
        if name in lengths and length != lengths[name]:
            problems.append(
                f"{source}:{first_lines[name]}: monologue {name!r} has {length} step(s) here and "
                f"{lengths[name]} in the linguistic table"
            )
    if problems:
        return None, sorted(problems, key=line_order)
    return table.p_l, []


@dataclass(frozen=True)
class FormsTable:
    """Counted referring expressions as arrays, indices into a LinguisticTable, in file order.

    ``utterance`` is the step t (1-based) and ``form`` an index into FORMS.
    """

    monologue: np.ndarray
    utterance: np.ndarray
    object: np.ndarray
    form: np.ndarray


def check_forms(frame: pd.DataFrame, source: str = "forms.csv") -> list[str]:
    """Return the problems a forms table has on its own: ids, steps and forms (empty if none)."""
    problems = _missing_columns(frame, FORMS_COLUMNS, source)
    if problems:
        return problems
    lines = row_lines(frame)
    for column in ("monologue", "object"):
        for i in np.flatnonzero(_text(frame[column]) == ""):
            problems.append(f"{source}:{lines[i]}: empty {column}")
    raw_utterance = _text(frame["utterance"])
    utterance, ok = _integers(raw_utterance)
    for i in np.flatnonzero(~(ok & (utterance >= 1))):
        problems.append(
            f"{source}:{lines[i]}: utterance {raw_utterance[i]!r} is not a positive integer"
        )
    form = _text(frame["form"])
    known = pd.Index(FORMS, dtype=object).get_indexer(form) >= 0
    for i in np.flatnonzero(~known):
        problems.append(f"{source}:{lines[i]}: form {form[i]!r} is not one of {', '.join(FORMS)}")
    return sorted(problems, key=line_order)


def parse_forms(
    frame: pd.DataFrame, linguistic: LinguisticTable, source: str = "forms.csv"
) -> tuple[FormsTable | None, list[str]]:
    """Check a forms table against a parsed linguistic table and turn it into arrays.

    Returns
    -------
    (table, problems)
        ``table`` is None whenever ``problems`` is not empty.
    """
    problems = check_forms(frame, source)
    if problems:
        return None, problems
    lines = row_lines(frame)
    monologue, monologue_text = _lookup(frame["monologue"], linguistic.monologues)
    obj, object_text = _lookup(frame["object"], linguistic.objects)
    utterance = _integers(_text(frame["utterance"]))[0]
    for i in np.flatnonzero(monologue < 0):
        problems.append(f"{source}:{lines[i]}: unknown monologue {monologue_text[i]!r}")
    for i in np.flatnonzero(obj < 0):
        problems.append(f"{source}:{lines[i]}: unknown object {object_text[i]!r}")
    known = monologue >= 0
    length = np.where(known, linguistic.lengths[np.maximum(monologue, 0)], 0)
    for i in np.flatnonzero(known & (utterance > length)):
        problems.append(
            f"{source}:{lines[i]}: utterance {utterance[i]} out of range 1..{length[i]} for "
            f"monologue {monologue_text[i]!r}"
        )
    if problems:
        return None, sorted(problems, key=line_order)
    form = pd.Index(FORMS, dtype=object).get_indexer(_text(frame["form"]))
    return FormsTable(monologue, utterance, obj, form.astype(np.int64)), []


_VALUE_MARK = "\x1e"


def _tokens(
    series: pd.Series, objects: tuple[str, ...]
) -> tuple[np.ndarray, np.ndarray, list[tuple[int, str]]]:
    """Split q2 values (";"-joined text or lists) into per-token arrays.

    Each distinct value is split once and the tokens are gathered back to the rows with numpy,
    since a crowd repeats the same few answers many times.

    Returns
    -------
    (row, object, issues)
        The row of each non-empty token and its index in ``objects`` (-1 if unknown); and
        (row, fault) for every unknown or repeated object.
    """
    values = series.to_numpy(dtype=object)
    is_text = np.fromiter((isinstance(v, str) for v in values), dtype=bool, count=len(values))
    if not is_text.all():
        values = values.copy()
        for i in np.flatnonzero(~is_text):
            v = values[i]
            if isinstance(v, (list, tuple, np.ndarray)):
                values[i] = ";".join(str(x) for x in v)
            elif v is None or pd.isna(v):
                values[i] = ""
            else:
                values[i] = str(v)
    codes, uniques = pd.factorize(values, use_na_sentinel=True)
    n_uniques = len(uniques)
    codes = np.where(codes < 0, n_uniques, codes)
    # One split of all distinct values joined with a marker between them: no per-token Python.
    joined = f";{_VALUE_MARK};".join([*uniques.tolist(), ""])
    pieces = joined.split(";")
    distinct = list(dict.fromkeys(pieces))
    number = {piece: k for k, piece in enumerate(distinct)}
    piece_codes = np.fromiter((number[p] for p in pieces), dtype=np.int64, count=len(pieces))
    stripped = np.asarray([p.strip() for p in distinct], dtype=object)
    mark = (np.asarray(distinct, dtype=object) == _VALUE_MARK)[piece_codes]
    value_of_piece = np.cumsum(mark)
    keep = ~mark & (stripped != "")[piece_codes]
    flat_value = value_of_piece[keep]
    flat = stripped[piece_codes[keep]]
    flat_object = pd.Index(objects, dtype=object).get_indexer(stripped)
    flat_object = flat_object[piece_codes[keep]]
    flat_repeated = _repeats(flat_value, flat_object, len(objects))
    length = np.bincount(flat_value, minlength=n_uniques + 1)
    offset = np.concatenate([[0], np.cumsum(length)[:-1]])
    row_length = length[codes]
    rows = np.repeat(np.arange(len(values), dtype=np.int64), row_length)
    starts = np.repeat(offset[codes] - (np.cumsum(row_length) - row_length), row_length)
    gather = starts + np.arange(len(rows), dtype=np.int64)

    # Faults belong to distinct values; only rows holding a faulty value get messages.
    faulty = np.zeros(n_uniques + 1, dtype=bool)
    faulty[flat_value[(flat_object < 0) | flat_repeated]] = True
    messages: dict[int, list[str]] = {}
    for value in np.flatnonzero(faulty):
        span = slice(offset[value], offset[value] + length[value])
        messages[int(value)] = [
            f"q2 names unknown object {token!r}" if obj < 0 else f"q2 lists object {token!r} twice"
            for token, obj, again in zip(
                flat[span], flat_object[span], flat_repeated[span], strict=True
            )
            if obj < 0 or again
        ]
    issues = [
        (int(row), message)
        for row in np.flatnonzero(faulty[codes])
        for message in messages[int(codes[row])]
    ]
    return rows, flat_object[gather], issues


def _repeats(group: np.ndarray, item: np.ndarray, n_items: int) -> np.ndarray:
    """Mark entries whose (group, item) occurred earlier in their group; unknown items never."""
    key = group * (n_items + 1) + item + 1
    repeated = np.zeros(len(key), dtype=bool)
    if len(key) and np.bincount(key).max(initial=0) > 1:
        repeated[np.unique(key, return_index=True)[1]] = True
        repeated = ~repeated
    return repeated & (item >= 0)


def _booleans(series: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """Return (values, ok mask) for true/false/1/0 columns, text or native."""
    codes, text = _factor(series.to_numpy(dtype=object))
    flags = [parse_flag(t) for t in text]
    true = np.asarray([f is True for f in flags], dtype=bool)
    false = np.asarray([f is False for f in flags], dtype=bool)
    return true[codes], (true | false)[codes]


def parse_responses(
    frame: pd.DataFrame,
    linguistic: LinguisticTable,
    source: str = "responses.csv",
) -> tuple[ResponseTable | None, list[str]]:
    """Check a responses table against a parsed linguistic table and turn it into arrays.

    Returns
    -------
    (table, problems)
        ``table`` is None whenever ``problems`` is not empty.
    """
    problems = _missing_columns(frame, RESPONSES_COLUMNS, source)
    if problems:
        return None, problems
    if len(frame) == 0:
        return None, [f"{source}:2: no data rows"]
    lines = row_lines(frame)
    objects = linguistic.objects

    participant = _text(frame["participant"])
    for i in np.flatnonzero(participant == ""):
        problems.append(f"{source}:{lines[i]}: empty participant")
    ids = pd.Series(participant, dtype=object)
    duplicated = ids.duplicated(keep="first").to_numpy() & (participant != "")
    if duplicated.any():
        first = pd.Series(lines, index=participant)
        first = first[~first.index.duplicated(keep="first")]
        for i in np.flatnonzero(duplicated):
            problems.append(
                f"{source}:{lines[i]}: duplicate participant {participant[i]!r} "
                f"(first on line {first[participant[i]]})"
            )

    monologue, monologue_text = _lookup(frame["monologue"], linguistic.monologues)
    for i in np.flatnonzero(monologue < 0):
        problems.append(f"{source}:{lines[i]}: unknown monologue {monologue_text[i]!r}")

    prefix_text = _text(frame["prefix"])
    prefix, prefix_ok = _integers(prefix_text)
    for i in np.flatnonzero(~prefix_ok):
        problems.append(f"{source}:{lines[i]}: prefix {prefix_text[i]!r} is not an integer")
    known = monologue >= 0
    length = np.where(known, linguistic.lengths[np.maximum(monologue, 0)], 0)
    out_of_range = prefix_ok & known & ((prefix < 1) | (prefix > length))
    for i in np.flatnonzero(out_of_range):
        problems.append(
            f"{source}:{lines[i]}: prefix {prefix_text[i]} out of range 1..{length[i]} for "
            f"monologue {monologue_text[i]!r}"
        )

    q1, q1_text = _lookup(frame["q1"], objects)
    for i in np.flatnonzero((q1 < 0) & (q1_text != "")):
        problems.append(f"{source}:{lines[i]}: q1 names unknown object {q1_text[i]!r}")

    q2_row, q2_object, issues = _tokens(frame["q2"], objects)
    problems += [f"{source}:{lines[row]}: {fault}" for row, fault in issues]

    attention, attention_ok = _booleans(frame["attention_passed"])
    raw_attention = _text(frame["attention_passed"])
    for i in np.flatnonzero(~attention_ok):
        problems.append(
            f"{source}:{lines[i]}: attention_passed {raw_attention[i]!r} is not true/false/1/0"
        )
    if problems:
        return None, sorted(problems, key=line_order)
    return (
        ResponseTable(
            participants=participant,
            monologue=monologue.astype(np.int64),
            prefix=prefix,
            q1=q1,
            q2_row=q2_row,
            q2_object=q2_object,
            attention_passed=attention,
        ),
        [],
    )


def line_order(problem: str) -> tuple[int, str]:
    """Sort key putting problems in file-line order."""
    try:
        return int(problem.split(":")[1]), problem
    except (IndexError, ValueError):
        return 0, problem


def parse_inputs(
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    *,
    linguistic_source: str = "linguistic.csv",
    responses_source: str = "responses.csv",
) -> tuple[LinguisticTable, ResponseTable]:
    """Parse both tables, raising InputError with every problem found."""
    table, problems = parse_linguistic(linguistic, linguistic_source)
    if table is None:
        raise InputError(problems)
    parsed, problems = parse_responses(responses, table, responses_source)
    if parsed is None:
        raise InputError(problems)
    if not parsed.attention_passed.any():
        # Nothing to train on; a store of responses (the survey's import) may still take them.
        raise InputError([f"{responses_source}:1: no participant passed the attention check"])
    return table, parsed


def validate_inputs(
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    *,
    linguistic_source: str = "linguistic.csv",
    responses_source: str = "responses.csv",
) -> list[str]:
    """Return every problem of the two tables as "FILE:LINE: fault" lines (empty when valid)."""
    try:
        parse_inputs(
            linguistic,
            responses,
            linguistic_source=linguistic_source,
            responses_source=responses_source,
        )
    except InputError as error:
        return error.problems
    return []


def linguistic_rows(frame: pd.DataFrame, source: str = "linguistic.csv") -> pd.DataFrame:
    """Return a valid linguistic table as typed rows: ids stripped, utterance int, N, M, T floats.

    The numbers are exactly those the engine computes with, before it normalises each row, so
    a store that keeps them and the engine's writer give back a file the engine reads the same.
    Raises InputError with every problem of an invalid table.
    """
    problems = parse_linguistic(frame, source)[1]
    if problems:
        raise InputError(problems)
    rows = pd.DataFrame(
        {
            "monologue": _text(frame["monologue"]),
            "utterance": _integers(_text(frame["utterance"]))[0],
            "object": _text(frame["object"]),
        }
    )
    for status in LINGUISTIC_STATUSES:
        rows[status] = _numbers(_text(frame[status]))
    rows.index = pd.Index(row_lines(frame), name="line")
    return rows


def validate_linguistic(frame: pd.DataFrame, source: str = "linguistic.csv") -> list[str]:
    """Return every problem of a linguistic table alone (empty when valid)."""
    return parse_linguistic(frame, source)[1]
