"""Referring forms read from a mention's words, and which expressions count (docs/design.md, protocol 3, step 24)."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from .linguistic import mention_steps, object_lists

# The forms in their fixed order: ties between forms (the majority model) break by it.
FORMS = ("it", "this", "that", "this_N", "that_N", "the_N", "a_N", "other")
IT_WORDS = frozenset({"it", "its", "itself"})
INDEFINITE_WORDS = frozenset({"a", "an", "some", "one"})
WORD = re.compile(r"[\w']+")
# The columns of forms.csv: one row per counted referring expression.
FORMS_COLUMNS = ("monologue", "utterance", "object", "form")


def form_of(text: str) -> str:
    """Return the referring form of a mention's text, one of FORMS."""
    words = WORD.findall(text.lower())
    if not words:
        return "other"
    first = words[0]
    if first in IT_WORDS:
        return "it"
    if first in ("this", "that"):
        return first if len(words) == 1 else f"{first}_N"
    if first == "the":
        return "the_N"
    if first in INDEFINITE_WORDS:
        return "a_N"
    return "other"


_SPAN = ["monologue", "utterance", "start", "end", "object"]


def forms_from_mentions(
    mentions: pd.DataFrame,
    utterances: pd.DataFrame,
    *,
    gold: pd.DataFrame | None = None,
    steps: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """Return the counted referring expressions of step 24, one row each, with their forms.

    Parameters
    ----------
    mentions : DataFrame
        monologue, utterance, annotator, objects (list of ids or ";"-joined text), start, end,
        text; one row per mention (the columns linguistic_from_mentions reads, and the span).
    utterances : DataFrame
        monologue, utterance, annotator: the utterances of every monologue each annotator
        submitted; a monologue's submitting annotators are the annotators listed for it.
    gold : DataFrame, optional
        monologue, utterance, object, status: adjudicated statuses. Where gold says N the
        object has no counted expression in that utterance; where it says M or T and no span
        reaches half of the annotators, the span most of them marked (the earliest of equals)
        counts, so that an adjudicated mention always has a form.
    steps : DataFrame, optional
        monologue, utterance, step, end, for probe points inside utterances (step 21): an
        expression is counted in its utterance as above and then belongs to the step in which
        its span ends, so that the ``utterance`` column holds steps, as linguistic.csv's does.

    Returns
    -------
    DataFrame
        monologue, utterance, object, form; sorted by monologue, utterance, object and the
        span's place in the utterance (the first expression of an object first).
    """
    submitted = utterances[["monologue", "utterance", "annotator"]].astype(
        {"monologue": str, "annotator": str}
    )
    n_annotators = submitted.drop_duplicates(["monologue", "annotator"]).groupby("monologue").size()
    rows = mentions[["monologue", "utterance", "annotator", "objects", "start", "end", "text"]]
    rows = rows.astype({"monologue": str, "annotator": str}).assign(
        utterance=rows["utterance"].astype(np.int64),
        objects=object_lists(rows["objects"]),
    )
    rows = rows.merge(
        submitted.astype({"utterance": np.int64}).drop_duplicates(),
        on=["monologue", "utterance", "annotator"],
    )
    links = rows.explode("objects").dropna(subset=["objects"]).rename(columns={"objects": "object"})
    links = links.drop_duplicates([*_SPAN, "annotator"])
    spans = (
        links.groupby(_SPAN, sort=False)
        .agg(marked=("annotator", "size"), text=("text", "first"))
        .reset_index()
    )
    spans["counted"] = spans["marked"] * 2 >= spans["monologue"].map(n_annotators).to_numpy()
    if gold is not None and len(gold):
        spans = _with_gold(spans, gold)
    counted = spans[spans["counted"]]
    if steps is not None and len(counted):
        counted = counted.assign(utterance=mention_steps(counted, steps))
    counted = counted.sort_values(
        ["monologue", "utterance", "object", "start", "end"], kind="mergesort"
    )
    out = pd.DataFrame(
        {
            "monologue": counted["monologue"].to_numpy(dtype=object),
            "utterance": counted["utterance"].to_numpy(dtype=np.int64),
            "object": counted["object"].to_numpy(dtype=object),
            "form": [form_of(text) for text in counted["text"]],
        },
        columns=list(FORMS_COLUMNS),
    )
    return out.astype({"utterance": np.int64})


def _with_gold(spans: pd.DataFrame, gold: pd.DataFrame) -> pd.DataFrame:
    """Return spans with ``counted`` decided by gold where an (utterance, object) has it."""
    keys = ["monologue", "utterance", "object"]
    gold = gold[[*keys, "status"]].astype({"monologue": str, "object": str})
    gold = gold.astype({"utterance": np.int64})
    spans = spans.merge(gold, on=keys, how="left")
    mentioned = spans["status"].isin(["M", "T"])
    spans.loc[spans["status"] == "N", "counted"] = False
    # An adjudicated mention without a span that reached half: the most marked span counts.
    without = mentioned & ~spans.groupby(keys)["counted"].transform("any")
    best = (
        spans[without]
        .sort_values(["marked", "start", "end"], ascending=[False, True, True], kind="mergesort")
        .drop_duplicates(keys)
        .index
    )
    spans.loc[best, "counted"] = True
    return spans.drop(columns=["status"])
