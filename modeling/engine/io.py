"""Reading the engine's input CSVs and writing its output files; the engine's only file I/O."""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from .cells import frame_csv, restore_frame
from .cues import CUE_STATUSES, CUES_COLUMNS
from .inputs import (
    FORMS_COLUMNS,
    LINGUISTIC_COLUMNS,
    RESPONSES_COLUMNS,
    InputError,
    check_forms,
    parse_flag,
    parse_linguistic,
    validate_inputs,
)
from .multimodal import MULTIMODAL_ROWS
from .results import EvaluationResult
from .statuses import COGNITIVE_STATUSES, LINGUISTIC_STATUSES

__all__ = [
    "InputError",
    "cues_csv",
    "forms_csv",
    "linguistic_csv",
    "read_cues",
    "read_forms",
    "read_linguistic",
    "read_responses",
    "read_table",
    "responses_csv",
    "validate_inputs",
    "write_cues",
    "write_engine_csvs",
    "write_outputs",
]


def read_table(path: str | os.PathLike, required: Iterable[str] = ()) -> pd.DataFrame:
    """Read a CSV as text columns indexed by file line, raising InputError on malformed files.

    Blank lines are skipped; the index (named "line") keeps each row's line in the file, so
    later problems can name it. A cell the writers neutralised for spreadsheets (an apostrophe
    before a leading ``=``, ``+``, ``-``, ``@``, tab or CR) loses that one apostrophe.
    """
    name = str(path)
    try:
        text = Path(path).read_bytes().decode("utf-8-sig")
    except FileNotFoundError:
        raise InputError([f"{name}:1: no such file"]) from None
    except UnicodeDecodeError:
        raise InputError([f"{name}:1: not UTF-8 text"]) from None
    except OSError as error:
        raise InputError([f"{name}:1: cannot read ({error.strerror})"]) from None
    read = _read_plain(text, name) if '"' not in text else None
    header, frame, problems = read if read is not None else _read_quoted(text, name)
    if header is None or not any(cell.strip() for cell in header):
        raise InputError([f"{name}:1: file is empty"])
    missing = [c for c in required if c not in header]
    problems = [f"{name}:1: missing column {c!r}" for c in missing] + problems
    if not missing and not problems and len(frame) == 0:
        problems.append(f"{name}:2: no data rows")
    if problems:
        raise InputError(problems)
    if "'" in text:
        # Cells the engine's writer neutralised for spreadsheets (see cells.py) read back as
        # they were; without an apostrophe in the file there is nothing to undo.
        restore_frame(frame)
    return frame


def _read_plain(text: str, name: str) -> tuple[list[str], pd.DataFrame, list[str]] | None:
    """Read a CSV without quotes with pandas' C parser, checking field counts with numpy.

    Returns None when the file needs the exact reader (whitespace-only lines, odd shapes).
    """
    raw = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    if raw.size == 0:
        return None
    breaks = np.flatnonzero(raw == ord("\n"))
    starts = np.concatenate([[0], breaks + 1])
    ends = np.append(breaks, raw.size)
    if starts[-1] == raw.size:
        starts, ends = starts[:-1], ends[:-1]
    # Commas per line from the comma positions: no per-byte temporaries beyond two masks.
    line_of_comma = np.searchsorted(ends, np.flatnonzero(raw == ord(",")))
    fields = np.bincount(line_of_comma, minlength=len(starts)) + 1
    length = ends - starts
    carriage = raw[np.maximum(ends - 1, 0)] == ord("\r")
    blank = (length == 0) | ((length == 1) & carriage)
    if blank[0]:
        return None
    # Lines of spaces would be rows to pandas but skipped by the exact reader.
    suspects = np.flatnonzero((fields == 1) & ~blank)
    if any(not raw[starts[i] : ends[i]].tobytes().strip() for i in suspects[:1000]):
        return None
    header = [cell.strip() for cell in raw[: ends[0]].tobytes().decode("utf-8").split(",")]
    data = np.flatnonzero(~blank[1:]) + 1
    wrong = data[fields[data] != fields[0]]
    problems = [f"{name}:{i + 1}: expected {fields[0]} fields, found {fields[i]}" for i in wrong]
    if problems:
        return header, pd.DataFrame(), problems
    frame = pd.read_csv(
        io.StringIO(text), dtype=str, na_filter=False, index_col=False, skip_blank_lines=True
    )
    if len(frame) != len(data) or len(frame.columns) != len(header):
        return None
    frame.columns = header
    frame.index = pd.Index(data + 1, name="line")
    return header, frame, []


def _read_quoted(text: str, name: str) -> tuple[list[str] | None, pd.DataFrame, list[str]]:
    """Read any CSV exactly with the csv module, naming the line of every faulty row."""
    reader = csv.reader(io.StringIO(text, newline=""))
    rows, lines, problems = [], [], []
    try:
        header = next(reader, None)
        if header is not None:
            width = len(header)
            for row in reader:
                if not any(cell.strip() for cell in row):
                    continue
                if len(row) != width:
                    problems.append(
                        f"{name}:{reader.line_num}: expected {width} fields, found {len(row)}"
                    )
                    continue
                rows.append(row)
                lines.append(reader.line_num)
    except csv.Error as error:
        return [""], pd.DataFrame(), [f"{name}:{reader.line_num}: malformed CSV ({error})"]
    if header is None:
        return None, pd.DataFrame(), problems
    header = [cell.strip() for cell in header]
    columns = list(zip(*rows, strict=True)) if rows else [()] * len(header)
    frame = pd.DataFrame(
        {
            column: pd.Series(values, dtype=object)
            for column, values in zip(header, columns, strict=True)
        }
    )
    frame.index = pd.Index(lines, name="line")
    return header, frame, problems


def read_linguistic(path: str | os.PathLike) -> pd.DataFrame:
    """Read and check a linguistic.csv, raising InputError with every problem found."""
    frame = read_table(path, LINGUISTIC_COLUMNS)
    problems = parse_linguistic(frame, str(path))[1]
    if problems:
        raise InputError(problems)
    return frame


def read_responses(path: str | os.PathLike) -> pd.DataFrame:
    """Read a responses.csv; validate_inputs checks its rows against the linguistic table."""
    return read_table(path, RESPONSES_COLUMNS)


def read_forms(path: str | os.PathLike) -> pd.DataFrame:
    """Read and check a forms.csv on its own; evaluate checks its ids against linguistic.csv."""
    frame = read_table(path, FORMS_COLUMNS)
    problems = check_forms(frame, str(path))
    if problems:
        raise InputError(problems)
    return frame


def read_cues(path: str | os.PathLike) -> pd.DataFrame:
    """Read a cues.csv (protocol step 22); evaluate checks it against linguistic.csv."""
    return read_table(path, CUES_COLUMNS)


def _atomic_write(path: Path, text: str) -> None:
    """Write text through a temporary file in the same folder, so readers never see half a file."""
    fd, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def predictions_frame(evaluation: EvaluationResult) -> pd.DataFrame:
    """Return the evaluation's predictions flattened to the predictions.csv table."""
    models = evaluation.models
    rows = evaluation.predictions
    data: dict[str, list] = {
        "monologue": [r.monologue for r in rows],
        "object": [r.object for r in rows],
        "utterance": [r.utterance for r in rows],
        "truth": [r.truth for r in rows],
        "n_responses": [r.n_responses for r in rows],
    }
    for k, status in enumerate(COGNITIVE_STATUSES):
        data[f"n_{status}"] = [r.crowd[k] for r in rows]
    for k, status in enumerate(LINGUISTIC_STATUSES):
        data[f"p_{status}"] = [r.linguistic[k] for r in rows]
    if rows and rows[0].cues is not None:
        for k, cue in enumerate(CUE_STATUSES):
            data[f"p_{cue}"] = [r.cues[k] for r in rows]
    for model in models:
        data[f"{model}"] = [r.predicted[model] for r in rows]
        for k, status in enumerate(COGNITIVE_STATUSES):
            data[f"{model}_{status}"] = [r.beliefs[model][k] for r in rows]
    return pd.DataFrame(data)


def table_frame(evaluation: EvaluationResult) -> pd.DataFrame:
    """Return the trained table and its counts as the paper's 9x3 layout."""
    table, counts = evaluation.table, evaluation.counts
    rows = []
    for i, previous in enumerate(COGNITIVE_STATUSES):
        for j, linguistic in enumerate(LINGUISTIC_STATUSES):
            row = {"previous": previous, "linguistic": linguistic}
            row.update({s: table[i, j, k] for k, s in enumerate(COGNITIVE_STATUSES)})
            row.update({f"count_{s}": counts[i, j, k] for k, s in enumerate(COGNITIVE_STATUSES)})
            rows.append(row)
    return pd.DataFrame(rows)


def multimodal_table_frame(evaluation: EvaluationResult) -> pd.DataFrame:
    """Return the multimodal table (protocol step 23) and its counts, 27 rows of (S', L, C)."""
    rows = []
    for i, j, previous, linguistic, cue in MULTIMODAL_ROWS:
        row = {"previous": previous, "linguistic": linguistic, "cue": cue}
        row.update({s: evaluation.table_mm[i, j, k] for k, s in enumerate(COGNITIVE_STATUSES)})
        row.update(
            {f"count_{s}": evaluation.counts_mm[i, j, k] for k, s in enumerate(COGNITIVE_STATUSES)}
        )
        if evaluation.table_mm_ml is not None:
            row.update(
                {
                    f"ml_{s}": evaluation.table_mm_ml[i, j, k]
                    for k, s in enumerate(COGNITIVE_STATUSES)
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)


def comparisons_frame(evaluation: EvaluationResult) -> pd.DataFrame:
    """Return the evaluation's McNemar comparisons as the comparisons.csv table."""
    return pd.DataFrame([c.to_dict() for c in evaluation.comparisons])


def write_outputs(
    evaluation: EvaluationResult, out_dir: str | os.PathLike, target_per_cell: int | None = None
) -> list[Path]:
    """Write evaluation.json, predictions.csv, table.csv, comparisons.csv and report.md.

    With cues, table_mm.csv too (the multimodal tables, protocol step 23).

    report.md warns of a small sample, below target_per_cell too where given.

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    contents = {
        "evaluation.json": json.dumps(evaluation.to_dict(), indent=1, allow_nan=False) + "\n",
        "predictions.csv": frame_csv(predictions_frame(evaluation)),
        "table.csv": frame_csv(table_frame(evaluation)),
        "comparisons.csv": frame_csv(comparisons_frame(evaluation)),
        "report.md": evaluation.summary(target_per_cell).as_markdown(),
    }
    if evaluation.table_mm is not None:
        contents["table_mm.csv"] = frame_csv(multimodal_table_frame(evaluation))
    written = []
    for name, text in contents.items():
        _atomic_write(folder / name, text)
        written.append(folder / name)
    return written


def _joined(value) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        return ";".join(str(v) for v in value)
    return "" if value is None or pd.isna(value) else str(value)


def linguistic_csv(linguistic: pd.DataFrame) -> str:
    """Return a linguistic table as linguistic.csv text: the one writer of the format.

    Numbers are written at full precision (the shortest text that reads back as the same
    float), so a table read, stored and written again gives the same bytes.
    """
    return frame_csv(linguistic[list(LINGUISTIC_COLUMNS)])


def forms_csv(forms: pd.DataFrame) -> str:
    """Return a forms table as forms.csv text, rows in the order given: the one writer of the format."""
    return frame_csv(forms[list(FORMS_COLUMNS)])


def cues_csv(cues: pd.DataFrame) -> str:
    """Return a cues table as cues.csv text: the one writer of the format.

    Numbers are written at full precision, as linguistic.csv's are.
    """
    return frame_csv(cues[list(CUES_COLUMNS)])


def responses_csv(responses: pd.DataFrame) -> str:
    """Return a responses table as responses.csv text: the one writer of the format.

    q1 and q2 lists are joined by ";" and attention_passed is written "true" or "false".
    """
    resp = responses[list(RESPONSES_COLUMNS)].copy()
    resp["q1"] = resp["q1"].map(_joined)
    resp["q2"] = resp["q2"].map(_joined)
    passed = resp["attention_passed"].map(lambda v: parse_flag(v) is True)
    resp["attention_passed"] = np.where(passed.to_numpy(dtype=bool), "true", "false")
    return frame_csv(resp)


def write_engine_csvs(
    linguistic: pd.DataFrame, responses: pd.DataFrame, out_dir: str | os.PathLike
) -> list[Path]:
    """Write the two input tables as linguistic.csv and responses.csv in the canonical format.

    Text cells go through cells.neutralise, which read_table undoes, so ids such as ``=x`` or
    ``-3`` survive a write and a read exactly.
    """
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / "linguistic.csv", folder / "responses.csv"]
    _atomic_write(paths[0], linguistic_csv(linguistic))
    _atomic_write(paths[1], responses_csv(responses))
    return paths


def write_cues(cues: pd.DataFrame, out_dir: str | os.PathLike) -> Path:
    """Write a cues table as cues.csv in out_dir; return the file."""
    path = Path(out_dir) / "cues.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    _atomic_write(path, cues_csv(cues))
    return path


def write_plan(plan: dict, curve: pd.DataFrame, out_dir: str | os.PathLike) -> list[Path]:
    """Write a study plan's plan.json and its power curve as power.csv; return the files."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    contents = {
        "plan.json": json.dumps(plan, indent=1, allow_nan=False) + "\n",
        "power.csv": frame_csv(curve),
    }
    for name, text in contents.items():
        _atomic_write(folder / name, text)
    return [folder / name for name in contents]
