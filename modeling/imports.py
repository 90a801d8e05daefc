"""Importing a data set in the engine's two-CSV format into a study (or a new one), all or nothing.

The linguistic table is stored as read, as the study's "imported" source, so that the study
evaluates exactly as the engine's command line on the same two files.
"""

import os

import numpy as np
import pandas as pd
from django.contrib.auth.models import AbstractBaseUser
from django.core.exceptions import ValidationError
from django.db import transaction

from annotator.services import gold_import
from modeling import selectors
from modeling.engine.inputs import InputError, linguistic_rows, validate_inputs
from modeling.engine.io import read_linguistic, read_responses
from modeling.engine.statuses import LINGUISTIC_STATUSES
from modeling.models import ImportedStatus
from modeling.services.data import LINGUISTIC_NAME, RESPONSES_NAME
from modeling.services.errors import ModelingError
from studies.grid_scene import grid_scene_create
from studies.memberships import study_owner_give
from studies.models import Monologue, SceneObject, Study, Utterance
from studies.validators import SLUG_RE, field_problems
from survey.errors import ImportProblems
from survey.services.imports import participants_import


def _lines(linguistic: pd.DataFrame) -> np.ndarray:
    """Return the file line of every row (the reader's index, else counted after the header)."""
    if linguistic.index.name == "line":
        return linguistic.index.to_numpy()
    return np.arange(len(linguistic)) + 2


def _gold_rows(rows: pd.DataFrame) -> list[tuple[str, int, str, str]]:
    """Return the table as adjudicated gold when every row is one-hot, else no rows.

    A one-hot table is the same data as gold and as the imported source, and gold is what the
    agreement and adjudication pages show; a fractional table has no gold form.
    """
    values = rows[list(LINGUISTIC_STATUSES)].to_numpy(dtype=float)
    top = values.argmax(axis=1)
    if not np.isclose(values, np.eye(3)[top], atol=1e-9).all():
        return []
    return [
        (m, int(t), o, LINGUISTIC_STATUSES[k])
        for m, t, o, k in zip(
            rows["monologue"], rows["utterance"], rows["object"], top, strict=True
        )
    ]


def _imported_statuses_store(*, study: Study, rows: pd.DataFrame) -> int:
    """Replace the study's imported linguistic table with rows; return the rows stored."""
    utterances = {
        (u.monologue.slug, u.order): u.pk
        for u in Utterance.objects.filter(monologue__study=study).select_related("monologue")
    }
    objects = dict(SceneObject.objects.filter(study=study).values_list("slug", "pk"))
    ImportedStatus.objects.filter(utterance__monologue__study=study).delete()
    created = ImportedStatus.objects.bulk_create(
        (
            ImportedStatus(
                utterance_id=utterances[(m, int(t))],
                scene_object_id=objects[o],
                n=float(n),
                m=float(pm),
                t=float(pt),
            )
            for m, t, o, n, pm, pt in rows[
                ["monologue", "utterance", "object", *LINGUISTIC_STATUSES]
            ].itertuples(index=False, name=None)
        ),
        batch_size=2000,
    )
    return len(created)


class NamedPath(os.PathLike):
    """A file's path that names itself by name in problems (an upload's role, not a folder's)."""

    def __init__(self, path: str | os.PathLike, name: str):
        self.path, self.name = os.fspath(path), name

    def __fspath__(self) -> str:
        return self.path

    def __str__(self) -> str:
        return self.name


def engine_files_read(
    *, linguistic: str | os.PathLike, responses: str | os.PathLike
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Read a linguistic.csv and a responses.csv, raising ModelingError with both files' problems."""
    problems = []
    frames = []
    for path, read in ((linguistic, read_linguistic), (responses, read_responses)):
        try:
            frames.append(read(path))
        except InputError as error:
            problems += error.problems
    if problems:
        raise ModelingError(problems)
    return frames[0], frames[1]


def _study_matching_problems(*, study: Study, linguistic: pd.DataFrame, source: str) -> list[str]:
    """Return where the data set's monologue, utterance and object ids do not fit the study."""
    problems = []
    lines = _lines(linguistic)
    lengths = {m.slug: m.utterances.count() for m in study.monologues.all()}
    objects = set(selectors.study_object_slugs(study=study))
    monologue = linguistic["monologue"].astype(str).str.strip().to_numpy()
    obj = linguistic["object"].astype(str).str.strip().to_numpy()
    utterance = linguistic["utterance"].astype(float).astype(int).to_numpy()
    reported: set[tuple[str, str]] = set()
    for line, m, o, t in zip(lines, monologue, obj, utterance, strict=True):
        if m not in lengths and ("monologue", m) not in reported:
            reported.add(("monologue", m))
            problems.append(
                f"{source}:{line}: monologue {m!r} is not in study {study.slug!r} "
                f"(it has {', '.join(sorted(lengths)) or 'none'})"
            )
        if o not in objects and ("object", o) not in reported:
            reported.add(("object", o))
            problems.append(
                f"{source}:{line}: object {o!r} is not in study {study.slug!r} "
                f"(it has {', '.join(sorted(objects)) or 'none'})"
            )
        if m in lengths and t > lengths[m] and ("utterance", f"{m}:{t}") not in reported:
            reported.add(("utterance", f"{m}:{t}"))
            problems.append(
                f"{source}:{line}: monologue {m!r} has {lengths[m]} utterances in the study, "
                f"not {t}"
            )
    present = set(obj)
    missing = sorted(objects - present)
    if missing:
        problems.append(
            f"{source}:1: the study's object(s) {', '.join(missing)} are not in the data set "
            "(it must list every object of the study)"
        )
    for m in sorted(set(monologue) & set(lengths)):
        longest = int(utterance[monologue == m].max())
        if longest < lengths[m]:
            problems.append(
                f"{source}:1: monologue {m!r} has {lengths[m]} utterances in the study but "
                f"{longest} in the data set"
            )
    return problems


def _id_problems(linguistic: pd.DataFrame, source: str) -> list[str]:
    """Return the data set's ids that cannot name a new study's monologues and objects."""
    problems = []
    fields = {
        "monologue": [(Monologue, "slug"), (Monologue, "title")],
        "object": [(SceneObject, "slug"), (SceneObject, "label")],
    }
    for column, targets in fields.items():
        values = linguistic[column].astype(str).str.strip().to_numpy()
        first_lines = {}
        for line, value in zip(_lines(linguistic), values, strict=True):
            first_lines.setdefault(value, line)
        for value in sorted(first_lines):
            where = f"{source}:{first_lines[value]}: {column} id {value!r}"
            if not SLUG_RE.match(value):
                problems.append(
                    f"{where} cannot name a new study's {column}: "
                    "use lower-case letters, digits, '-' and '_'"
                )
                continue
            stored = {"slug": value, "label": value, "title": _monologue_title(value)}
            reasons = {
                p for model, name in targets for p in field_problems(model, name, stored[name])
            }
            problems += [
                f"{where} cannot name a new study's {column}: {reason}"
                for reason in sorted(reasons)
            ]
    return problems


def _monologue_title(slug: str) -> str:
    return f"Monologue {slug}"


def _study_title(slug: str) -> str:
    return f"Imported data set {slug}"


def _study_create_for_data(*, slug: str, linguistic: pd.DataFrame) -> Study:
    """Create a study whose monologues, utterances and objects are named by the data set's ids."""
    monologues = sorted(set(linguistic["monologue"].astype(str).str.strip()))
    objects = sorted(set(linguistic["object"].astype(str).str.strip()))
    lengths = (
        linguistic.assign(
            monologue=linguistic["monologue"].astype(str).str.strip(),
            utterance=linguistic["utterance"].astype(float).astype(int),
        )
        .groupby("monologue")["utterance"]
        .max()
    )
    study = Study.objects.create(
        slug=slug,
        title=_study_title(slug),
        description=(
            "Imported from a linguistic.csv and responses.csv in the engine's format: its "
            "monologues, utterances and objects are named by the data set's ids, the utterances "
            "have no text or audio of their own, and the scene is a generated grid with one "
            "labelled box per object (replace it in the admin for a real survey). The linguistic "
            "table is stored as read (the source “imported”; one-hot tables also as "
            "adjudicated gold) and participants as imported."
        ),
    )
    grid_scene_create(study=study, slugs=objects)
    for order, slug_m in enumerate(monologues, start=1):
        monologue = Monologue.objects.create(
            study=study, slug=slug_m, title=_monologue_title(slug_m), order=order
        )
        Utterance.objects.bulk_create(
            Utterance(
                monologue=monologue,
                order=t,
                text=f"Utterance {t} of monologue {slug_m} (imported data set; no text).",
            )
            for t in range(1, int(lengths[slug_m]) + 1)
        )
    return study


@transaction.atomic
def engine_data_import(
    *,
    slug: str,
    linguistic: pd.DataFrame,
    responses: pd.DataFrame,
    create: bool = False,
    user: AbstractBaseUser | None = None,
    linguistic_source: str = LINGUISTIC_NAME,
    responses_source: str = RESPONSES_NAME,
) -> tuple[Study, int, int]:
    """Load an engine data set into a study: the table as its imported source, people as imported.

    Checked by the engine's validation, then against the study's ids; all or nothing. The
    linguistic table replaces the study's imported one, fractional rows and all; a table of
    one-hot rows is stored as adjudicated gold too. Returns (study, linguistic rows stored,
    participants stored).
    """
    problems = validate_inputs(
        linguistic,
        responses,
        linguistic_source=linguistic_source,
        responses_source=responses_source,
    )
    if problems:
        raise ModelingError(problems)
    existing = Study.objects.filter(slug=slug).first()
    if create and existing is not None:
        raise ModelingError(
            [f"study {slug!r} already exists; leave out --create to import into it"]
        )
    if not create and existing is None:
        raise ModelingError([f"no study {slug!r}; add --create to make one from the data set"])
    if create and not SLUG_RE.match(slug):
        raise ModelingError([f"{slug!r} is not a valid study slug"])
    if create:
        problems = field_problems(Study, "slug", slug) + field_problems(
            Study, "title", _study_title(slug)
        )
        if problems:
            raise ModelingError([f"study slug {slug!r}: {p}" for p in problems])
    rows = linguistic_rows(linguistic, linguistic_source)
    if create:
        problems = _id_problems(linguistic, linguistic_source)
    else:
        problems = _study_matching_problems(
            study=existing, linguistic=linguistic, source=linguistic_source
        )
    if problems:
        raise ModelingError(problems)
    if create:
        study = _study_create_for_data(slug=slug, linguistic=linguistic)
        study_owner_give(study=study, owner=user)
    else:
        study = existing
    try:
        n_statuses = _imported_statuses_store(study=study, rows=rows)
        gold_import(study=study, rows=_gold_rows(rows), user=user)
        n_participants = participants_import(study=study, rows=responses, source=responses_source)
    except ImportProblems as error:
        raise ModelingError(error.problems) from None
    except ValidationError as error:
        raise ModelingError([f"{linguistic_source}: {p}" for p in error.messages]) from None
    return study, n_statuses, n_participants
