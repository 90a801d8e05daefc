"""What the agreement page shows of the items: which of them, and each annotator's column."""

from typing import Any

Span = dict[str, Any]
SpansByItem = dict[tuple[str, int, str], list[Span]]

# Where spans overlap, a character shows the strongest mark on it.
_MARK_RANK = {"": 0, "other": 1, "linked": 2, "topic": 3}


def highlight_segments(text: str, spans: list[Span], scene_object: str) -> list[dict]:
    """Cut text into segments marked by whether a span links scene_object, as topic or not."""
    marks = [""] * len(text)
    for span in spans:
        if scene_object in span["objects"]:
            kind = "topic" if span["topic"] else "linked"
        else:
            kind = "other"
        for index in range(span["start"], min(span["end"], len(text))):
            if _MARK_RANK[kind] > _MARK_RANK[marks[index]]:
                marks[index] = kind
    segments: list[dict] = []
    for char, mark in zip(text, marks, strict=True):
        if segments and segments[-1]["mark"] == mark:
            segments[-1]["text"] += char
        else:
            segments.append({"text": char, "mark": mark})
    return segments


def agreement_items_shown(items: list[dict], spans: SpansByItem, show: str) -> list[dict]:
    """Return the items that the page's show filter keeps (any other value keeps them all)."""
    if show == "disagreements":
        return [item for item in items if not item["unanimous"]]
    if show == "mentioned":
        return [item for item in items if set(item["labels"].values()) != {"N"}]
    if show == "remarks":
        # Items whose object some annotator linked with a note or as unsure.
        remarked = {
            (row["monologue"], row["utterance"], slug)
            for rows in spans.values()
            for row in rows
            if row["note"] or row["unsure"]
            for slug in row["objects"]
        }
        return [i for i in items if (i["monologue"], i["utterance"], i["object"]) in remarked]
    return items


def agreement_columns(item: dict, spans: SpansByItem, annotators: list[str]) -> list[dict]:
    """Return one column per annotator of item: their label, highlighted text and remarks."""
    columns = []
    for name in annotators:
        own = spans.get((item["monologue"], item["utterance"], name), [])
        columns.append(
            {
                "annotator": name,
                "status": item["labels"].get(name, ""),
                "segments": highlight_segments(item["text"], own, item["object"]),
                # Every remark of the utterance: a doubt about another object's mention
                # ("or the box?") bears on this object too.
                "remarks": [span for span in own if span["note"] or span["unsure"]],
            }
        )
    return columns
