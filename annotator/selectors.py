"""Read queries of annotation: assignments, mentions, progress, tables for the engine."""

from collections import Counter, defaultdict
from functools import cached_property
from typing import Any

import pandas as pd
from django.contrib.auth import get_user_model
from django.contrib.auth.models import AbstractBaseUser
from django.db.models import Count, Exists, Prefetch, Q, QuerySet

from annotator import suggester
from annotator.models import (
    Adjudication,
    AnnotationSettings,
    Assignment,
    Mention,
    MentionAction,
    Submission,
    SuggestionRejection,
)
from core.roles import ANNOTATOR, is_annotator
from modeling.engine.agreement import agreement
from modeling.engine.linguistic import (
    annotator_labels,
    linguistic_from_mentions,
    linguistic_from_steps,
)
from studies.models import Monologue, SceneObject, Study, Utterance
from studies.steps import step_frame, study_has_inner_probe_points, study_steps
from studies.validators import alias_list

NOT_STARTED = "not_started"
STATE_LABELS = {
    NOT_STARTED: "Not started",
    Submission.State.IN_PROGRESS: "In progress",
    Submission.State.SUBMITTED: "Submitted",
}


def annotation_settings_for(*, study: Study) -> AnnotationSettings:
    """Return the study's annotation settings (the defaults when none are stored)."""
    if Study.annotation_settings.is_cached(study):
        # Loaded along with the study by select_related: None when the study has none.
        found = getattr(study, "annotation_settings", None)
    else:
        found = AnnotationSettings.objects.filter(study=study).first()
    # study_id, not study: an unsaved instance must not become study.annotation_settings.
    return found or AnnotationSettings(study_id=study.id)


def annotator_users() -> QuerySet:
    """Return every active user with the annotator role, by username."""
    return (
        get_user_model()
        .objects.filter(is_active=True, groups__name=ANNOTATOR)
        .distinct()
        .order_by("username")
    )


def user_is_annotator(user: AbstractBaseUser) -> bool:
    """Return whether user has the annotator role, asking the database once per request."""
    # core.roles reads a user's roles once per user object, which lives as long as the request.
    return is_annotator(user)


def monologue_is_assigned(*, annotator: AbstractBaseUser, monologue: Monologue) -> bool:
    """Return whether annotator may annotate monologue."""
    if not user_is_annotator(annotator):
        return False
    mode = annotation_settings_for(study=monologue.study).assignment_mode
    if mode == AnnotationSettings.AssignmentMode.EVERYONE:
        return True
    return Assignment.objects.filter(annotator=annotator, monologue=monologue).exists()


def assigned_monologues(*, annotator: AbstractBaseUser, study: Study) -> QuerySet[Monologue]:
    """Return the monologues of study that annotator may annotate, in order."""
    monologues = study.monologues.order_by("order")
    if not is_annotator(annotator):
        return monologues.none()
    mode = annotation_settings_for(study=study).assignment_mode
    if mode == AnnotationSettings.AssignmentMode.EVERYONE:
        return monologues
    return monologues.filter(assignments__annotator=annotator)


def monologue_progress(*, annotator: AbstractBaseUser, study: Study) -> list[dict[str, Any]]:
    """Return the annotator's monologues with their state and numbers of mentions."""
    monologues = list(
        assigned_monologues(annotator=annotator, study=study).annotate(
            n_utterances=Count("utterances", distinct=True)
        )
    )
    states = dict(
        Submission.objects.filter(annotator=annotator, monologue__in=monologues).values_list(
            "monologue_id", "state"
        )
    )
    counts = dict(
        Mention.objects.filter(annotator=annotator, utterance__monologue__in=monologues)
        .values_list("utterance__monologue_id")
        .annotate(n=Count("id"))
        .values_list("utterance__monologue_id", "n")
    )
    rows = []
    for monologue in monologues:
        n_mentions = counts.get(monologue.id, 0)
        state = states.get(monologue.id) or NOT_STARTED
        if state == Submission.State.IN_PROGRESS and not n_mentions:
            state = NOT_STARTED
        rows.append(
            {
                "monologue": monologue,
                "state": state,
                "state_label": STATE_LABELS[state],
                "n_mentions": n_mentions,
            }
        )
    return rows


def next_monologue(*, annotator: AbstractBaseUser, monologue: Monologue) -> Monologue | None:
    """Return the annotator's first unsubmitted monologue after monologue, wrapping around."""
    submitted = Submission.objects.filter(
        annotator=annotator, state=Submission.State.SUBMITTED
    ).values("monologue_id")
    others = list(
        assigned_monologues(annotator=annotator, study=monologue.study)
        .exclude(id=monologue.id)
        .exclude(id__in=submitted)
        .only("id", "slug", "title", "order")
    )
    after = [m for m in others if (m.order, m.id) > (monologue.order, monologue.id)]
    return (after or others or [None])[0]


def submission_state(*, annotator: AbstractBaseUser, monologue: Monologue) -> str:
    """Return the annotator's submission state of monologue (in_progress when none)."""
    found = Submission.objects.filter(annotator=annotator, monologue=monologue).first()
    return found.state if found else Submission.State.IN_PROGRESS


def mentions_for_monologue(
    *, annotator: AbstractBaseUser, monologue: Monologue
) -> QuerySet[Mention]:
    """Return the annotator's own mentions of monologue with their objects."""
    return (
        Mention.objects.filter(annotator=annotator, utterance__monologue=monologue)
        .select_related("utterance")
        .prefetch_related(Prefetch("objects_linked", queryset=SceneObject.objects.only("id")))
        .order_by("utterance__order", "start", "end", "id")
    )


def suggestions_for_monologue(
    *, annotator: AbstractBaseUser, monologue: Monologue, utterance_id: int | None = None
) -> dict[int, list[dict[str, Any]]]:
    """Return, per utterance, the mentions suggested to annotator from their own links only."""
    study = monologue.study
    if not annotation_settings_for(study=study).suggestions:
        return {}
    rows = monologue.utterances.all()
    if utterance_id is not None:
        rows = rows.filter(id=utterance_id)
    # Whether the monologue is submitted (then nothing is suggested) comes in the same query.
    submitted = Submission.objects.filter(
        annotator=annotator, monologue=monologue, state=Submission.State.SUBMITTED
    )
    found = list(rows.annotate(read_only=Exists(submitted)).values_list("id", "text", "read_only"))
    utterances = {pk: text for pk, text, _ in found}
    result: dict[int, list[dict[str, Any]]] = {k: [] for k in utterances}
    if not found or found[0][2]:
        return result
    objects = [
        suggester.Named(id=pk, label=label, aliases=tuple(alias_list(aliases)))
        for pk, label, aliases in study.scene_objects.values_list("id", "label", "aliases")
    ]
    # Only this annotator's mentions: another's work never shapes what they are offered.
    links: dict[int, tuple[str, list[int]]] = {}
    hidden: dict[int, list[tuple[int, int]]] = defaultdict(list)
    rows = Mention.objects.filter(annotator=annotator, utterance__monologue__study=study)
    for pk, text, utt, start, end, object_id in rows.order_by().values_list(
        "id", "text", "utterance_id", "start", "end", "objects_linked__id"
    ):
        entry = links.setdefault(pk, (text, []))
        if object_id is not None:
            entry[1].append(object_id)
        if utt in utterances and (start, end) not in hidden[utt]:
            hidden[utt].append((start, end))
    rejected = SuggestionRejection.objects.filter(annotator=annotator, utterance_id__in=utterances)
    for utt, start, end in rejected.values_list("utterance_id", "start", "end"):
        hidden[utt].append((start, end))
    lexicon = suggester.lexicon_build(objects=objects, links=links.values())
    for utt, text in utterances.items():
        found = suggester.suggest(text=text, lexicon=lexicon, objects=objects, hidden=hidden[utt])
        result[utt] = [
            {
                "utterance": utt,
                "start": s.start,
                "end": s.end,
                "text": s.text,
                "objects": list(s.objects),
                "score": s.score,
                "source": s.source,
            }
            for s in found
        ]
    return result


def history_state(*, annotator: AbstractBaseUser, monologue: Monologue) -> dict[str, int]:
    """Return how many actions the annotator can undo and redo on monologue."""
    return MentionAction.objects.filter(annotator=annotator, monologue=monologue).aggregate(
        can_undo=Count("id", filter=Q(undone=False)), can_redo=Count("id", filter=Q(undone=True))
    )


def submission_checks(*, annotator: AbstractBaseUser, monologue: Monologue) -> dict[str, list]:
    """List utterances with mentions but no topic, and with more topics than allowed."""
    max_topics = annotation_settings_for(study=monologue.study).max_topics
    per_utterance: dict[int, list[bool]] = defaultdict(list)
    for mention in Mention.objects.filter(annotator=annotator, utterance__monologue=monologue):
        per_utterance[mention.utterance_id].append(mention.is_topic)
    missing, too_many = [], []
    for utterance in monologue.utterances.order_by("order"):
        flags = per_utterance.get(utterance.id, [])
        n_topics = sum(flags)
        if flags and not n_topics:
            missing.append({"utterance": utterance.order, "text": utterance.text})
        if n_topics > max_topics:
            too_many.append(
                {"utterance": utterance.order, "text": utterance.text, "topics": n_topics}
            )
    return {"max_topics": max_topics, "missing_topic": missing, "too_many_topics": too_many}


def study_utterances(*, study: Study) -> QuerySet[Utterance]:
    """Return every utterance of study by monologue order and utterance order."""
    return (
        Utterance.objects.filter(monologue__study=study)
        .select_related("monologue")
        .order_by("monologue__order", "order")
    )


def submitted_annotators(*, study: Study) -> dict[str, list[str]]:
    """Return, per monologue slug, the usernames of annotators who submitted it."""
    result: dict[str, list[str]] = {m.slug: [] for m in study.monologues.order_by("order")}
    rows = (
        Submission.objects.filter(monologue__study=study, state=Submission.State.SUBMITTED)
        .values_list("monologue__slug", "annotator__username")
        .order_by("monologue__order", "annotator__username")
    )
    for slug, username in rows:
        result[slug].append(username)
    return result


def annotation_rows(
    *, study: Study, submitted_only: bool = True, submitted: dict[str, list[str]] | None = None
) -> list[dict[str, Any]]:
    """Return one dict per mention: monologue, utterance, annotator, span, objects, flags, note.

    A caller that already holds submitted_annotators(study) passes it as submitted.
    """
    mentions = (
        Mention.objects.filter(utterance__monologue__study=study)
        .select_related("utterance__monologue", "annotator")
        .only(
            *("start", "end", "text", "is_topic", "is_unsure", "note", "suggested"),
            *("utterance__order", "utterance__monologue__slug", "annotator__username"),
        )
        .prefetch_related(Prefetch("objects_linked", queryset=SceneObject.objects.only("slug")))
        .order_by("utterance__monologue__order", "utterance__order", "annotator__username", "start")
    )
    submitted_pairs = {
        (monologue, username)
        for monologue, usernames in (submitted or submitted_annotators(study=study)).items()
        for username in usernames
    }
    rows = []
    for mention in mentions:
        monologue = mention.utterance.monologue.slug
        username = mention.annotator.get_username()
        if submitted_only and (monologue, username) not in submitted_pairs:
            continue
        rows.append(
            {
                "monologue": monologue,
                "utterance": mention.utterance.order,
                "annotator": username,
                "start": mention.start,
                "end": mention.end,
                "text": mention.text,
                "objects": [obj.slug for obj in mention.objects_linked.all()],
                "topic": mention.is_topic,
                "unsure": mention.is_unsure,
                "note": mention.note,
                "suggested": mention.suggested,
            }
        )
    return rows


MENTION_COLUMNS = [
    "monologue",
    "utterance",
    "annotator",
    "objects",
    "topic",
    "start",
    "end",
    "text",
]


def mention_rows(*, study: Study) -> pd.DataFrame:
    """Return the engine's plain mentions table of the submitted annotations of study."""
    return pd.DataFrame(annotation_rows(study=study), columns=MENTION_COLUMNS)


def gold_statuses(*, study: Study) -> dict[tuple[str, int, str], str]:
    """Return the current gold status per (monologue slug, utterance order, object slug)."""
    rows = (
        Adjudication.objects.filter(utterance__monologue__study=study, is_current=True)
        .exclude(status="")
        .values_list(
            "utterance__monologue__slug", "utterance__order", "scene_object__slug", "status"
        )
    )
    return {(m, u, o): s for m, u, o, s in rows}


def adjudication_history(*, study: Study) -> QuerySet[Adjudication]:
    """Return every adjudication of study, newest first, with who decided."""
    return Adjudication.objects.filter(utterance__monologue__study=study).select_related(
        "utterance__monologue", "scene_object", "decided_by"
    )


class SubmittedAnnotations:
    """A study's submitted annotations, each table read or computed at most once.

    For one request that shows them several ways (the agreement page, agreement.json); made
    anew for each, so it never outlives the data it read.
    """

    def __init__(self, study: Study) -> None:
        self.study = study

    @cached_property
    def submitted(self) -> dict[str, list[str]]:
        """Return, per monologue slug, the usernames of annotators who submitted it."""
        return submitted_annotators(study=self.study)

    @cached_property
    def rows(self) -> list[dict[str, Any]]:
        """Return the submitted mentions as annotation_rows gives them."""
        return annotation_rows(study=self.study, submitted=self.submitted)

    @cached_property
    def utterances(self) -> list[Utterance]:
        """Return the study's utterances with their monologues, in order."""
        return list(study_utterances(study=self.study))

    @cached_property
    def engine_inputs(self) -> tuple[pd.DataFrame, pd.DataFrame, list[str]]:
        """Return the engine's mentions table, submitted-utterances table and object ids."""
        utterance_rows = [
            {"monologue": u.monologue.slug, "utterance": u.order, "annotator": username}
            for u in self.utterances
            for username in self.submitted[u.monologue.slug]
        ]
        utterances = pd.DataFrame(utterance_rows, columns=["monologue", "utterance", "annotator"])
        objects = list(self.study.scene_objects.order_by("order").values_list("slug", flat=True))
        return pd.DataFrame(self.rows, columns=MENTION_COLUMNS), utterances, objects

    @cached_property
    def labels(self) -> pd.DataFrame:
        """Return each submitting annotator's N/M/T label per utterance x object."""
        return annotator_labels(*self.engine_inputs)


def annotator_label_table(*, study: Study) -> pd.DataFrame:
    """Return each submitting annotator's N/M/T label per utterance x object."""
    return SubmittedAnnotations(study).labels


# Where the annotation app's linguistic table comes from: the annotators' mean, or adjudicated
# gold replacing it where set.
LINGUISTIC_SOURCES = ("mean", "gold")


def linguistic_table(*, study: Study, source: str = "mean") -> pd.DataFrame:
    """Return the study's linguistic.csv table (gold, where set, replaces the mean)."""
    if source not in LINGUISTIC_SOURCES:
        raise ValueError(f"source must be 'mean' or 'gold', not {source!r}")
    mentions, utterances, objects = SubmittedAnnotations(study).engine_inputs
    columns = ["monologue", "utterance", "object", "N", "M", "T"]
    annotated = set(utterances["monologue"])
    gold = gold_statuses(study=study) if source == "gold" else {}
    gold_frame = pd.DataFrame(
        [(m, u, o, s) for (m, u, o), s in gold.items() if m in annotated],
        columns=["monologue", "utterance", "object", "status"],
    )
    # Probe points inside utterances make the engine's utterances the steps (protocol 3);
    # without them the table is the paper's, computed exactly as before.
    steps = study_steps(study=study) if study_has_inner_probe_points(study=study) else None
    if len(utterances) and steps is not None:
        table = linguistic_from_steps(
            mentions, utterances, objects, step_frame(steps), gold=gold_frame
        )
    elif len(utterances):
        table = linguistic_from_mentions(mentions, utterances, objects, gold=gold_frame)
    else:
        table = pd.DataFrame(columns=columns)
    # A monologue nobody annotated still belongs in the table when gold covers all of it
    # (an imported, already adjudicated data set).
    extra = []
    for monologue in study.monologues.order_by("order"):
        if monologue.slug in annotated:
            continue
        orders = list(monologue.utterances.values_list("order", flat=True))
        keys = [(monologue.slug, u, o) for u in orders for o in objects]
        if not keys or not all(key in gold for key in keys):
            continue
        # Per step: gold N throughout, M or T at the utterance's last step (nobody annotated).
        cuts = steps[monologue.slug] if steps is not None else None
        for m, u, o in keys:
            status = gold[(m, u, o)]
            rows = (
                [(u, True)]
                if cuts is None
                else [(step.number, step.ends_utterance) for step in cuts if step.utterance == u]
            )
            for number, last in rows:
                here = status if last or status == "N" else "N"
                extra.append(
                    {
                        "monologue": m,
                        "utterance": number,
                        "object": o,
                        **{s: float(here == s) for s in "NMT"},
                    }
                )
    if extra:
        table = pd.concat([table, pd.DataFrame(extra, columns=columns)], ignore_index=True)
    table["utterance"] = table["utterance"].astype(int)
    return table.sort_values(["monologue", "utterance", "object"], kind="mergesort").reset_index(
        drop=True
    )[columns]


def agreement_items(
    *,
    study: Study,
    monologue: str | None = None,
    scene_object: str | None = None,
    annotations: SubmittedAnnotations | None = None,
) -> list[dict[str, Any]]:
    """Return every utterance x object with each annotator's label, the majority and gold."""
    annotations = annotations or SubmittedAnnotations(study)
    labels = annotations.labels
    gold = gold_statuses(study=study)
    texts = {(u.monologue.slug, u.order): u.text for u in annotations.utterances}
    items = []
    # One pass over the table's columns, items in the order they first appear: a pandas group
    # per item cost as much as the rest of the agreement page together.
    grouped: dict[tuple[str, int, str], list[tuple[str, str]]] = {}
    columns = ("monologue", "utterance", "object", "annotator", "status")
    for m, u, o, annotator, status in zip(*(labels[c] for c in columns), strict=True):
        grouped.setdefault((m, int(u), o), []).append((annotator, status))
    for (m, u, o), group in grouped.items():
        if (monologue and m != monologue) or (scene_object and o != scene_object):
            continue
        counts = Counter(status for _, status in group)
        top, n_top = counts.most_common(1)[0]
        items.append(
            {
                "monologue": m,
                "utterance": u,
                "object": o,
                "text": texts[(m, u)],
                "labels": dict(group),
                "majority": top if n_top * 2 > len(group) else "",
                "unanimous": len(counts) == 1,
                "gold": gold.get((m, u, o), ""),
            }
        )
    return items


def agreement_summary(
    *, study: Study, annotations: SubmittedAnnotations | None = None
) -> dict[str, Any]:
    """Return Fleiss' and Cohen's kappa of the complete status table, from modeling.engine."""
    labels = (annotations or SubmittedAnnotations(study)).labels
    if labels["annotator"].nunique() < 2:
        return {"available": False, "reason": "At least two annotators must submit a monologue."}
    return {"available": True, **agreement(labels).to_dict()}


def suggestion_priming(
    *, study: Study, annotations: SubmittedAnnotations | None = None
) -> dict[str, Any]:
    """Return agreement and accept rate apart for suggested and hand-made submitted mentions.

    An item (utterance x object) counts as suggested when any submitted mention linking the
    object there was an accepted suggestion, and as unsuggested when it is mentioned only by
    hand; items nobody mentioned belong to neither.
    """
    annotations = annotations or SubmittedAnnotations(study)
    rows = annotations.rows
    submitted = {
        (monologue, username)
        for monologue, usernames in annotations.submitted.items()
        for username in usernames
    }
    rejections = Counter(
        username
        for monologue, username in SuggestionRejection.objects.filter(
            utterance__monologue__study=study
        ).values_list("utterance__monologue__slug", "annotator__username")
        if (monologue, username) in submitted
    )
    per_annotator: dict[str, Counter] = defaultdict(Counter)
    items: dict[bool, set[tuple[str, int, str]]] = {True: set(), False: set()}
    for row in rows:
        per_annotator[row["annotator"]]["suggested" if row["suggested"] else "by_hand"] += 1
        for slug in row["objects"]:
            items[row["suggested"]].add((row["monologue"], row["utterance"], slug))
    items[False] -= items[True]
    labels = annotations.labels
    several = labels["annotator"].nunique() >= 2

    def kappa(keys: set) -> float | None:
        if not several or not keys:
            return None
        index = list(zip(labels["monologue"], labels["utterance"], labels["object"], strict=True))
        chosen = labels[[key in keys for key in index]]
        return agreement(chosen).fleiss_kappa

    def rate(accepted: int, rejected: int) -> float | None:
        return accepted / (accepted + rejected) if accepted + rejected else None

    annotators = []
    for username in sorted(set(per_annotator) | set(rejections)):
        counts = per_annotator[username]
        annotators.append(
            {
                "annotator": username,
                "suggested": counts["suggested"],
                "by_hand": counts["by_hand"],
                "rejected": rejections[username],
                "accept_rate": rate(counts["suggested"], rejections[username]),
            }
        )
    accepted = sum(a["suggested"] for a in annotators)
    rejected = sum(a["rejected"] for a in annotators)
    return {
        "suggested": {
            "n_mentions": accepted,
            "n_items": len(items[True]),
            "fleiss_kappa": kappa(items[True]),
        },
        "unsuggested": {
            "n_mentions": sum(a["by_hand"] for a in annotators),
            "n_items": len(items[False]),
            "fleiss_kappa": kappa(items[False]),
        },
        "rejected": rejected,
        "accept_rate": rate(accepted, rejected),
        "annotators": annotators,
    }


def assignment_pairs(*, study: Study) -> set[tuple[int, int]]:
    """Return the study's explicit assignments as (annotator id, monologue id) pairs."""
    return set(
        Assignment.objects.filter(monologue__study=study).values_list(
            "annotator_id", "monologue_id"
        )
    )


def submission_table(*, study: Study) -> dict[tuple[int, int], Submission]:
    """Return the study's submissions by (annotator id, monologue id)."""
    return {
        (s.annotator_id, s.monologue_id): s
        for s in Submission.objects.filter(monologue__study=study)
    }


def spans_by_item(
    *, study: Study, annotations: SubmittedAnnotations | None = None
) -> dict[tuple[str, int, str], list[dict[str, Any]]]:
    """Return the submitted mentions grouped by (monologue, utterance, annotator)."""
    grouped: dict[tuple[str, int, str], list[dict[str, Any]]] = defaultdict(list)
    for row in (annotations or SubmittedAnnotations(study)).rows:
        grouped[(row["monologue"], row["utterance"], row["annotator"])].append(row)
    return grouped
