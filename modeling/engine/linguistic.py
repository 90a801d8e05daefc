"""Linguistic statuses (N, M, T) of every object in every utterance, from annotators' mentions."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .statuses import LINGUISTIC_STATUSES

_KEYS = ["monologue", "utterance", "annotator"]


def object_lists(values: pd.Series) -> pd.Series:
    """Return mention links as lists of object ids (lists, tuples or ";"-joined text)."""

    def as_list(value):
        if isinstance(value, str):
            return [v.strip() for v in value.split(";") if v.strip()]
        if isinstance(value, (list, tuple, np.ndarray, set, frozenset)):
            return [str(v) for v in value]
        if value is None or pd.isna(value):
            return []
        return [str(value)]

    return values.map(as_list)


def _per_annotator(
    mentions: pd.DataFrame, utterances: pd.DataFrame, objects: Sequence[str]
) -> pd.DataFrame:
    """Return, per submitted (monologue, utterance, annotator) x object, the link tallies.

    Columns: monologue, utterance, annotator, object, linked (bool), topic_links (topic-marked
    mentions linking the object), topic_total (topic-marked mentions of the utterance).
    """
    objects = [str(o) for o in objects]
    submitted = utterances[_KEYS].copy()
    submitted["monologue"] = submitted["monologue"].astype(str)
    submitted["annotator"] = submitted["annotator"].astype(str)
    submitted["utterance"] = submitted["utterance"].astype(np.int64)
    submitted = submitted.drop_duplicates()

    rows = mentions[[*_KEYS, "objects", "topic"]].copy()
    rows["monologue"] = rows["monologue"].astype(str)
    rows["annotator"] = rows["annotator"].astype(str)
    rows["utterance"] = rows["utterance"].astype(np.int64)
    rows["topic"] = rows["topic"].astype(bool)
    rows["mention"] = np.arange(len(rows))
    rows["objects"] = object_lists(rows["objects"])
    rows = rows.merge(submitted, on=_KEYS, how="inner")

    topic_total = rows[rows["topic"]].groupby(_KEYS).size().rename("topic_total")
    links = rows.explode("objects").dropna(subset=["objects"]).rename(columns={"objects": "object"})
    unknown = sorted(set(links["object"]) - set(objects))
    if unknown:
        raise ValueError(f"mentions link unknown object(s): {', '.join(map(repr, unknown))}")
    links = links.drop_duplicates(["mention", "object"])
    tallies = links.groupby([*_KEYS, "object"]).agg(
        linked=("mention", "size"), topic_links=("topic", "sum")
    )

    grid = submitted.merge(pd.DataFrame({"object": objects}), how="cross")
    grid = grid.merge(tallies.reset_index(), on=[*_KEYS, "object"], how="left")
    grid = grid.merge(topic_total.reset_index(), on=_KEYS, how="left")
    grid["linked"] = grid["linked"].fillna(0).astype(np.int64) > 0
    grid["topic_links"] = grid["topic_links"].fillna(0).astype(np.int64)
    grid["topic_total"] = grid["topic_total"].fillna(0).astype(np.int64)
    return grid


def linguistic_from_mentions(
    mentions: pd.DataFrame,
    utterances: pd.DataFrame,
    objects: Sequence[str],
    *,
    gold: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Return the linguistic table ``p_L`` (docs/design.md protocol step 3).

    Parameters
    ----------
    mentions : DataFrame
        monologue, utterance (1-based), annotator, objects (list/tuple of ids or ";"-joined
        text), topic (bool); one row per mention.
    utterances : DataFrame
        monologue, utterance, annotator: one row per utterance of every monologue each annotator
        submitted, so an annotator who mentioned nothing in an utterance still counts as N.
    objects : sequence of str
        Every object of the study.
    gold : DataFrame, optional
        monologue, utterance, object, status (N/M/T): adjudicated values that replace the mean.

    Returns
    -------
    DataFrame
        monologue, utterance, object, N, M, T — complete and sorted.
    """
    grid = _per_annotator(mentions, utterances, objects)
    share = np.where(
        grid["topic_total"] > 0, grid["topic_links"] / grid["topic_total"].clip(lower=1), 0.0
    )
    linked = grid["linked"].to_numpy()
    grid["N"] = np.where(linked, 0.0, 1.0)
    grid["T"] = np.where(linked, share, 0.0)
    grid["M"] = np.where(linked, 1.0 - share, 0.0)
    table = grid.groupby(["monologue", "utterance", "object"], as_index=False)[
        list(LINGUISTIC_STATUSES)
    ].mean()
    if gold is not None and len(gold):
        table = _apply_gold(table, gold)
    table = table.sort_values(["monologue", "utterance", "object"], kind="mergesort")
    return table[["monologue", "utterance", "object", *LINGUISTIC_STATUSES]].reset_index(drop=True)


def _apply_gold(table: pd.DataFrame, gold: pd.DataFrame) -> pd.DataFrame:
    """Replace the mean with a one-hot row wherever gold sets a status."""
    gold = gold[["monologue", "utterance", "object", "status"]].copy()
    gold["monologue"] = gold["monologue"].astype(str)
    gold["object"] = gold["object"].astype(str)
    gold["utterance"] = gold["utterance"].astype(np.int64)
    bad = sorted(set(gold["status"]) - set(LINGUISTIC_STATUSES))
    if bad:
        raise ValueError(f"gold status must be one of {LINGUISTIC_STATUSES}, got {bad}")
    keys = ["monologue", "utterance", "object"]
    merged = table.merge(gold, on=keys, how="outer", indicator=True)
    orphans = merged[merged["_merge"] == "right_only"]
    if len(orphans):
        first = orphans.iloc[0]
        raise ValueError(
            f"gold for monologue {first['monologue']!r} utterance {first['utterance']} object "
            f"{first['object']!r}, which no annotator submitted"
        )
    has_gold = merged["status"].notna().to_numpy()
    for status in LINGUISTIC_STATUSES:
        merged[status] = np.where(
            has_gold, (merged["status"] == status).astype(float), merged[status]
        )
    return merged.drop(columns=["status", "_merge"])


def annotator_labels(
    mentions: pd.DataFrame, utterances: pd.DataFrame, objects: Sequence[str]
) -> pd.DataFrame:
    """Return each annotator's single category per utterance x object, for agreement.

    T if any of the annotator's topic-marked mentions links the object, else M if any mention
    links it, else N (docs/design.md protocol step 3, last sentence).

    Returns
    -------
    DataFrame
        monologue, utterance, object, annotator, status — sorted.
    """
    grid = _per_annotator(mentions, utterances, objects)
    grid["status"] = np.where(grid["topic_links"] > 0, "T", np.where(grid["linked"], "M", "N"))
    grid = grid.sort_values(["monologue", "utterance", "object", "annotator"], kind="mergesort")
    return grid[["monologue", "utterance", "object", "annotator", "status"]].reset_index(drop=True)


def mention_steps(mentions: pd.DataFrame, steps: pd.DataFrame) -> np.ndarray:
    """Return the step of every mention: the first step of its utterance ending at or after it.

    ``steps`` holds monologue, utterance, step, end (the character offset where the step ends
    in its utterance); a mention belongs to the step in which its span ends (design.md step 21).
    """
    rows = mentions[["monologue", "utterance", "end"]].copy()
    rows["monologue"] = rows["monologue"].astype(str)
    rows["utterance"] = rows["utterance"].astype(np.int64)
    rows["mention"] = np.arange(len(rows))
    cuts = _steps_frame(steps).rename(columns={"end": "step_end"})
    joined = rows.merge(cuts, on=["monologue", "utterance"], how="left")
    missing = joined["step"].isna()
    if missing.any():
        first = joined[missing].iloc[0]
        raise ValueError(
            f"mention in monologue {first['monologue']!r} utterance {first['utterance']}, "
            "which has no steps"
        )
    after = joined[joined["end"] <= joined["step_end"]].groupby("mention")["step"].min()
    last = joined.groupby("mention")["step"].max()
    return after.reindex(last.index).fillna(last).astype(np.int64).to_numpy()


def _steps_frame(steps: pd.DataFrame) -> pd.DataFrame:
    frame = steps[["monologue", "utterance", "step", "end"]].copy()
    frame["monologue"] = frame["monologue"].astype(str)
    for column in ("utterance", "step", "end"):
        frame[column] = frame[column].astype(np.int64)
    return frame


def linguistic_from_steps(
    mentions: pd.DataFrame,
    utterances: pd.DataFrame,
    objects: Sequence[str],
    steps: pd.DataFrame,
    *,
    gold: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Return the linguistic table ``p_L`` per step, for probe points inside utterances.

    As ``linguistic_from_mentions``, with ``steps`` (monologue, utterance, step, end: every
    step of every monologue, numbered 1.. in each) cutting the utterances (design.md protocol
    step 21): a mention (which needs its ``end``) belongs to the step in which its span ends,
    and an utterance's topic marks count for every step of that utterance in which the object
    is mentioned. Gold, set per utterance, applies to its steps: N to all of them, M or T to
    those in which an annotator mentioned the object (its last step when none did).

    Returns
    -------
    DataFrame
        monologue, utterance (the step), object, N, M, T — complete and sorted.
    """
    cuts = _steps_frame(steps)
    per_utterance = _per_annotator(mentions, utterances, objects)
    by_step = mentions.copy()
    by_step["utterance"] = mention_steps(mentions, cuts) if len(mentions) else []
    submitted = utterances[_KEYS].copy()
    submitted["monologue"] = submitted["monologue"].astype(str)
    submitted["utterance"] = submitted["utterance"].astype(np.int64)
    step_rows = submitted.merge(cuts, on=["monologue", "utterance"], how="inner")
    step_rows = step_rows.assign(utterance=step_rows["step"])[_KEYS]
    grid = _per_annotator(by_step, step_rows, objects)[[*_KEYS, "object", "linked"]]
    grid = grid.rename(columns={"utterance": "step"}).merge(
        cuts[["monologue", "step", "utterance"]], on=["monologue", "step"], how="left"
    )
    grid = grid.merge(
        per_utterance[[*_KEYS, "object", "topic_links", "topic_total"]],
        on=[*_KEYS, "object"],
        how="left",
    )
    topic_total = grid["topic_total"].to_numpy()
    share = np.where(topic_total > 0, grid["topic_links"] / np.clip(topic_total, 1, None), 0.0)
    linked = grid["linked"].to_numpy()
    grid["N"] = np.where(linked, 0.0, 1.0)
    grid["T"] = np.where(linked, share, 0.0)
    grid["M"] = np.where(linked, 1.0 - share, 0.0)
    grid = grid.drop(columns=["utterance"]).rename(columns={"step": "utterance"})
    table = grid.groupby(["monologue", "utterance", "object"], as_index=False)[
        list(LINGUISTIC_STATUSES)
    ].mean()
    if gold is not None and len(gold):
        table = _apply_gold(table, step_gold(gold, cuts, table))
    table = table.sort_values(["monologue", "utterance", "object"], kind="mergesort")
    return table[["monologue", "utterance", "object", *LINGUISTIC_STATUSES]].reset_index(drop=True)


def step_gold(
    gold: pd.DataFrame, steps: pd.DataFrame, table: pd.DataFrame | None = None
) -> pd.DataFrame:
    """Return gold set per utterance as gold per step (see ``linguistic_from_steps``).

    ``table`` is the annotators' per-step table, which says where the object was mentioned
    (p_N < 1); without it the object counts as mentioned nowhere.
    """
    cuts = _steps_frame(steps)
    rows = gold[["monologue", "utterance", "object", "status"]].copy()
    rows["monologue"] = rows["monologue"].astype(str)
    rows["object"] = rows["object"].astype(str)
    rows["utterance"] = rows["utterance"].astype(np.int64)
    joined = rows.merge(cuts[["monologue", "utterance", "step"]], on=["monologue", "utterance"])
    mentioned: set[tuple[str, int, str]] = set()
    if table is not None:
        said = table[table["N"] < 1.0]
        mentioned = set(
            zip(said["monologue"].astype(str), said["utterance"], said["object"], strict=True)
        )
    joined["mentioned"] = [
        (m, int(s), o) in mentioned
        for m, s, o in zip(joined["monologue"], joined["step"], joined["object"], strict=True)
    ]
    key = ["monologue", "utterance", "object"]
    any_mentioned = joined.groupby(key)["mentioned"].transform("any")
    is_last = joined["step"] == joined.groupby(key)["step"].transform("max")
    keep = (joined["status"] == "N") | joined["mentioned"] | (~any_mentioned & is_last)
    chosen = joined[keep].drop(columns=["utterance", "mentioned"])
    return chosen.rename(columns={"step": "utterance"})[[*key, "status"]].reset_index(drop=True)
