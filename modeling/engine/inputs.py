"""Parsing and validation of the two engine input tables, linguistic and responses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .statuses import LINGUISTIC_STATUSES

LINGUISTIC_COLUMNS = ("monologue", "utterance", "object", *LINGUISTIC_STATUSES)
RESPONSES_COLUMNS = ("participant", "monologue", "prefix", "q1", "q2", "attention_passed")
SUM_TOLERANCE = 1e-6

_TRUE = frozenset({"true", "1", "yes"})
_FALSE = frozenset({"false", "0", "no"})


class InputError(ValueError):
    """Raised when input tables are invalid; ``problems`` holds one "FILE:LINE: fault" each."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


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


def _lines(frame: pd.DataFrame) -> np.ndarray:
    """Return the file line of each row: the index named "line" if present, else position + 2."""
    if frame.index.name == "line":
        return frame.index.to_numpy(dtype=np.int64)
    return np.arange(len(frame)) + 2


def _text(series: pd.Series) -> np.ndarray:
    """Return a column as stripped strings, missing values as ""."""
    values = series.to_numpy(dtype=object)
    missing = pd.isna(values)
    out = np.where(missing, "", values)
    return np.asarray([str(v).strip() for v in out], dtype=object)


def _missing_columns(frame: pd.DataFrame, required: tuple[str, ...], source: str) -> list[str]:
    missing = [c for c in required if c not in frame.columns]
    return [f"{source}:1: missing column {c!r}" for c in missing]


def _integers(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (integer values, ok mask) for text or numbers that must be whole numbers."""
    numbers = pd.to_numeric(pd.Series(values, dtype=object), errors="coerce").to_numpy(float)
    ok = np.isfinite(numbers) & (numbers == np.round(numbers))
    return np.where(ok, numbers, 0).astype(np.int64), ok


def parse_linguistic(
    frame: pd.DataFrame, source: str = "linguistic.csv"
) -> tuple[LinguisticTable | None, list[str]]:
    """Check a linguistic table (DESIGN.md "File formats") and turn it into arrays.

    Returns
    -------
    (table, problems)
        ``table`` is None whenever ``problems`` is not empty.
    """
    problems = _missing_columns(frame, LINGUISTIC_COLUMNS, source)
    if problems:
        return None, problems
    if len(frame) == 0:
        return None, [f"{source}:2: no data rows"]
    lines = _lines(frame)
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
    probabilities = np.zeros((len(frame), 3))
    for k, status in enumerate(LINGUISTIC_STATUSES):
        raw = _text(frame[status])
        numbers = pd.to_numeric(pd.Series(raw, dtype=object), errors="coerce").to_numpy(float)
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
            f"{source}:{lines[i]}: N + M + T = {totals[i]:.9g}, not 1 (within {SUM_TOLERANCE:g})"
        )
    row_ok &= (monologue != "") & (obj != "")
    if problems:
        return None, sorted(problems, key=_line_order)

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
        return None, problems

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
        return None, problems

    m_index = pd.Categorical(monologue, categories=monologues).codes
    o_index = pd.Categorical(obj, categories=objects).codes
    p_l = np.zeros((len(monologues), int(lengths.max()), len(objects), 3))
    p_l[m_index, utterance - 1, o_index] = probabilities / totals[:, None]
    return LinguisticTable(monologues, objects, lengths, p_l), []


def _tokens(series: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """Split q2 values (";"-joined text or lists) into (row index, stripped token) arrays."""
    values = series.to_numpy(dtype=object)
    is_text = np.fromiter((isinstance(v, str) for v in values), dtype=bool, count=len(values))
    missing = np.fromiter(
        (not isinstance(v, (list, tuple, np.ndarray)) and bool(pd.isna(v)) for v in values),
        dtype=bool,
        count=len(values),
    )
    if np.all(is_text | missing):
        lists = pd.Series(np.where(missing, "", values), dtype=object).str.split(";")
    else:
        lists = pd.Series(
            [
                [] if gone else (v.split(";") if text else [str(x) for x in v])
                for v, text, gone in zip(values, is_text, missing, strict=True)
            ],
            dtype=object,
        )
    exploded = lists.explode()
    rows = exploded.index.to_numpy()
    tokens = exploded.to_numpy(dtype=object)
    keep = ~pd.isna(tokens)
    rows, tokens = rows[keep], tokens[keep]
    tokens = np.asarray(pd.Series(tokens, dtype=object).str.strip().to_numpy(), dtype=object)
    keep = tokens != ""
    return rows[keep].astype(np.int64), tokens[keep]


def _booleans(series: pd.Series) -> tuple[np.ndarray, np.ndarray]:
    """Return (values, ok mask) for true/false/1/0 columns, text or native."""
    values = series.to_numpy(dtype=object)
    text = np.asarray([str(v).strip().lower() for v in values], dtype=object)
    text = np.where(pd.isna(values), "", text)
    is_true = np.isin(text, list(_TRUE | {"1.0"}))
    is_false = np.isin(text, list(_FALSE | {"0.0"}))
    return is_true, is_true | is_false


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
    lines = _lines(frame)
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

    monologue_text = _text(frame["monologue"])
    monologue = pd.Categorical(monologue_text, categories=linguistic.monologues).codes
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
            f"{source}:{lines[i]}: prefix {prefix[i]} out of range 1..{length[i]} for "
            f"monologue {monologue_text[i]!r}"
        )

    q1_text = _text(frame["q1"])
    q1 = pd.Categorical(q1_text, categories=objects).codes.astype(np.int64)
    for i in np.flatnonzero((q1 < 0) & (q1_text != "")):
        problems.append(f"{source}:{lines[i]}: q1 names unknown object {q1_text[i]!r}")

    q2_row, q2_token = _tokens(frame["q2"])
    q2_object = pd.Categorical(q2_token, categories=objects).codes.astype(np.int64)
    for k in np.flatnonzero(q2_object < 0):
        problems.append(f"{source}:{lines[q2_row[k]]}: q2 names unknown object {q2_token[k]!r}")
    pairs = pd.DataFrame({"row": q2_row, "object": q2_object})
    repeated = pairs.duplicated().to_numpy() & (q2_object >= 0)
    for k in np.flatnonzero(repeated):
        problems.append(f"{source}:{lines[q2_row[k]]}: q2 lists object {q2_token[k]!r} twice")

    attention, attention_ok = _booleans(frame["attention_passed"])
    raw_attention = _text(frame["attention_passed"])
    for i in np.flatnonzero(~attention_ok):
        problems.append(
            f"{source}:{lines[i]}: attention_passed {raw_attention[i]!r} is not true/false/1/0"
        )
    if not problems and not attention.any():
        problems.append(f"{source}:1: no participant passed the attention check")
    if problems:
        return None, sorted(problems, key=_line_order)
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


def _line_order(problem: str) -> tuple[int, str]:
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


def validate_linguistic(frame: pd.DataFrame, source: str = "linguistic.csv") -> list[str]:
    """Return every problem of a linguistic table alone (empty when valid)."""
    return parse_linguistic(frame, source)[1]
