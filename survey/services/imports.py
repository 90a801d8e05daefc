"""Writes of a responses table into a study as completed participants."""

import math
import secrets
from collections.abc import Iterable, Mapping, Sequence
from itertools import repeat
from typing import Any

import numpy as np
import pandas as pd
from django.db import connection, connections, models, transaction
from django.utils import timezone

from modeling.engine.inputs import LinguisticTable, line_order, parse_responses, row_lines
from studies.models import Study
from studies.steps import study_steps
from survey.errors import ImportProblems, shown
from survey.models import Answer, Cell, Participant, Question, QuestionOrder, State
from survey.selectors.dashboard import cell_loads
from survey.services.cells import cells_sync
from survey.services.participants import completion_codes


def _cell_for(
    candidates: list[Cell], loads: dict[int, int], placed: dict[int, int], order: str
) -> Cell | None:
    """Return the cell of one imported row: the row's question order, else the least filled."""
    if order and any(cell.question_order for cell in candidates):
        candidates = [cell for cell in candidates if cell.question_order == order]
    # As live assignment: fewest valid completions and reservations, then fewest of this file.
    return min(candidates, key=lambda c: (loads.get(c.pk, 0), placed[c.pk]), default=None)


def _study_ids(study: Study) -> LinguisticTable:
    """Return the study's monologues, step counts and objects as the engine checks ids."""
    steps = study_steps(study=study)
    lengths = {slug: len(steps[slug]) for slug in sorted(steps)}
    objects = tuple(study.scene_objects.order_by("slug").values_list("slug", flat=True))
    return LinguisticTable(
        monologues=tuple(lengths),
        objects=objects,
        lengths=np.asarray(list(lengths.values()), dtype=np.int64),
        p_l=np.zeros((len(lengths), 0, len(objects), 3)),
    )


def _storage_problems(
    frame: pd.DataFrame, *, study: Study, source: str, lines: np.ndarray
) -> list[str]:
    """Return what the file's format allows but the study's participants cannot hold."""
    problems = []
    existing = set(
        Participant.objects.filter(study=study, platform=Participant.Platform.DIRECT)
        .exclude(worker_id="")
        .values_list("worker_id", flat=True)
    )
    id_length = Participant._meta.get_field("worker_id").max_length
    for line, pid in zip(lines, frame["participant"].map(_text), strict=True):
        if "\x00" in pid:
            problems.append(f"{source}:{line}: participant {shown(pid)} contains a NUL character")
        elif len(pid) > id_length:
            problems.append(f"{source}:{line}: participant is longer than {id_length} characters")
        elif pid in existing:
            problems.append(f"{source}:{line}: participant {pid!r} is already in this study")
    if "question_order" in frame.columns:
        orders = [o.value for o in QuestionOrder]
        for line, order in zip(lines, frame["question_order"].map(_text), strict=True):
            if order and order not in orders:
                problems.append(
                    f"{source}:{line}: question_order {shown(order)} is not {' or '.join(orders)}"
                )
    return problems


def _text(value: Any) -> str:
    """Return a cell as stripped text; None and NaN (pandas' empty cell) are empty."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(value).strip()


IMPORT_BATCH = 2000


def _prepared(field: models.Field, values: Sequence[Any], db: Any) -> list[Any]:
    """Return field.get_db_prep_save of each value, once per distinct value (answers repeat)."""
    done: dict[Any, Any] = {}
    out = []
    for value in values:
        key = tuple(value) if isinstance(value, list) else value
        if key not in done:
            done[key] = field.get_db_prep_save(value, db)
        out.append(done[key])
    return out


def _rows_insert(
    model: type[models.Model], *, common: dict[str, Any], varying: dict[str, Sequence[Any]]
) -> None:
    """Insert rows of model: the common values in every row, the varying ones row by row.

    On PostgreSQL the rows go through COPY: building a model instance and statement parameters
    for each row was most of an import's time (benchmarks/import_bench.py). Elsewhere they go
    through bulk_create in batches. Either way each field's own get_db_prep_save prepares it.
    """
    n = len(next(iter(varying.values())))
    if connection.vendor != "postgresql":
        for start in range(0, n, IMPORT_BATCH):
            model.objects.bulk_create(
                model(**common, **{name: values[i] for name, values in varying.items()})
                for i in range(start, min(n, start + IMPORT_BATCH))
            )
        return
    # The wrapper itself, not the thread-local proxy `connection`: it is asked once per value.
    db = connections[model.objects.db]
    template = model(**common)
    fields = [f for f in model._meta.concrete_fields if not f.primary_key]
    fixed = {
        f.attname: f.get_db_prep_save(f.pre_save(template, True), db)
        for f in fields
        if f.attname not in varying
    }
    by_attname = {f.attname: f for f in fields}
    prepared = {name: _prepared(by_attname[name], values, db) for name, values in varying.items()}
    quote = db.ops.quote_name
    columns = ", ".join(quote(f.column) for f in fields)
    with db.cursor() as cursor:
        statement = f"COPY {quote(model._meta.db_table)} ({columns}) FROM STDIN"
        columns_values = [
            prepared[f.attname] if f.attname in prepared else repeat(fixed[f.attname], n)
            for f in fields
        ]
        with cursor.cursor.copy(statement) as copy:
            for row in zip(*columns_values, strict=True):
                copy.write_row(row)


@transaction.atomic
def participants_import(
    *,
    study: Study,
    rows: pd.DataFrame | Iterable[Mapping[str, Any]],
    simulated: bool = False,
    source: str = "responses.csv",
) -> int:
    """Store a responses table (read_responses' frame, or its rows) as completed participants.

    All or nothing. The participants are flagged imported, or simulated for a crowd drawn by the
    engine. The engine's parser checks the format and the ids against the study, with its
    messages ``file:line: problem`` (lines from the frame's index, else from line 2). An
    optional ``question_order`` column gives a row's order; without it, a counterbalanced
    study's rows go to the order cell of their monologue and prefix that is least filled.
    """
    frame = rows if isinstance(rows, pd.DataFrame) else pd.DataFrame(list(rows))
    if len(frame) == 0:
        return 0
    lines = row_lines(frame)
    ids = _study_ids(study)
    parsed, problems = parse_responses(frame, ids, source)
    if "participant" in frame.columns:
        problems = sorted(
            problems + _storage_problems(frame, study=study, source=source, lines=lines),
            key=line_order,
        )
    if problems:
        raise ImportProblems(problems)
    if not Cell.objects.filter(study=study, active=True).exists():
        cells_sync(study=study)
    cells: dict[tuple[int, int], list[Cell]] = {}
    monologue_index = {slug: k for k, slug in enumerate(ids.monologues)}
    for cell in Cell.objects.filter(study=study, active=True).select_related("monologue"):
        key = (monologue_index[cell.monologue.slug], cell.prefix)
        cells.setdefault(key, []).append(cell)
    now = timezone.now()
    loads = cell_loads(study=study, now=now)
    placed = {cell.pk: 0 for group in cells.values() for cell in group}
    orders = [o.value for o in QuestionOrder]
    given = (
        frame["question_order"].map(_text).tolist()
        if "question_order" in frame.columns
        else [""] * len(frame)
    )
    chosen_cells = []
    for n, (m, prefix, passed, order) in enumerate(
        zip(
            parsed.monologue.tolist(),
            parsed.prefix.tolist(),
            parsed.attention_passed.tolist(),
            given,
            strict=True,
        )
    ):
        cell = _cell_for(cells.get((m, prefix), []), loads, placed, order)
        if cell is None:
            problems.append(
                f"{source}:{lines[n]}: the study has no active cell "
                f"{ids.monologues[m]} prefix {prefix}"
            )
            continue
        placed[cell.pk] += 1
        if passed:
            loads[cell.pk] = loads.get(cell.pk, 0) + 1
        chosen_cells.append((cell, cell.question_order or order or orders[n % 2]))
    if problems:
        raise ImportProblems(problems)
    objects = np.asarray(ids.objects, dtype=object)
    q1 = [[objects[k]] if k >= 0 else [] for k in parsed.q1.tolist()]
    # q2's tokens come row by row in file order: split them at the rows' boundaries.
    q2_counts = np.bincount(parsed.q2_row, minlength=len(frame))
    q2 = np.split(objects[parsed.q2_object], np.cumsum(q2_counts)[:-1])
    participant_common = {
        "study": study,
        "platform": Participant.Platform.DIRECT,
        "state": State.COMPLETED,
        "is_imported": not simulated,
        "is_simulated": simulated,
        "consent_at": now,
        "completed_at": now,
    }
    worker_ids = [str(pid) for pid in parsed.participants]
    _rows_insert(
        Participant,
        common=participant_common,
        varying={
            "token": [secrets.token_urlsafe(24) for _ in worker_ids],
            "worker_id": worker_ids,
            "cell_id": [cell.pk for cell, _ in chosen_cells],
            "question_order": [order for _, order in chosen_cells],
            "attention_passed": parsed.attention_passed.tolist(),
            "completion_code": completion_codes(len(frame)),
        },
    )
    # Every row of this import, and only those, was completed at `now`; ids are unique.
    pk_of = dict(
        Participant.objects.filter(
            study=study, platform=Participant.Platform.DIRECT, completed_at=now
        ).values_list("worker_id", "pk")
    )
    pks = [pk_of[pid] for pid in worker_ids]
    chosen = [answer for i in range(len(frame)) for answer in (q1[i], q2[i].tolist())]
    _rows_insert(
        Answer,
        common={"answered_at": now},
        varying={
            "participant_id": [pk for pk in pks for _ in range(2)],
            "question": [Question.Q1.value, Question.Q2.value] * len(frame),
            "chosen": chosen,
            "none_chosen": [not answer for answer in chosen],
        },
    )
    return len(frame)
