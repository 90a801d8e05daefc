"""The demo annotations: loaded by seed_demo, idempotent, plausible."""

import io

import pytest

from annotator.demo import demo_annotations, seed_demo, span_offsets
from annotator.models import Mention, Submission
from annotator.selectors import linguistic_table


def test_span_offsets_finds_whole_words_only():
    text = "Open it and take the second tube out of it."
    assert span_offsets(text, "it") == (5, 7)
    assert span_offsets(text, "it", 2) == (40, 42)
    with pytest.raises(ValueError, match="does not occur 3"):
        span_offsets(text, "it", 3)


def test_seed_demo_annotates_all_sixteen_utterances_and_submits(annotated_demo):
    for username in ("annotator1", "annotator2", "annotator3"):
        assert (
            Submission.objects.filter(
                annotator__username=username, state=Submission.State.SUBMITTED
            ).count()
            == 4
        )
        orders = set(
            Mention.objects.filter(annotator__username=username).values_list(
                "utterance__monologue__slug", "utterance__order"
            )
        )
        assert len(orders) == 16
    table = linguistic_table(study=annotated_demo)
    assert len(table) == 16 * 8
    # m1 utterance 2: two annotators marked two topics, so "it" and the connection split T.
    row = table[(table.monologue == "m1") & (table.utterance == 2) & (table.object == "tube-1")]
    assert row[["N", "M", "T"]].to_numpy().tolist() == [
        [0.0, pytest.approx(1 / 3), pytest.approx(2 / 3)]
    ]


def test_seed_demo_twice_changes_nothing(annotated_demo):
    before = sorted(
        Mention.objects.values_list("annotator__username", "utterance_id", "start", "end")
    )
    seed_demo(study=annotated_demo, stdout=io.StringIO())
    after = sorted(
        Mention.objects.values_list("annotator__username", "utterance_id", "start", "end")
    )
    assert before == after


def test_seed_demo_without_the_demo_users_skips_them(demo_study):
    lines = []

    class Out:
        def write(self, text):
            lines.append(text)

    seed_demo(study=demo_study, stdout=Out())
    assert Mention.objects.count() == 0
    assert any("No user annotator1" in line for line in lines)


def test_demo_file_spans_are_in_the_text(demo_study):
    monologues = {m.slug: m for m in demo_study.monologues.all()}
    for per_monologue in demo_annotations().values():
        for slug, per_utterance in per_monologue.items():
            for order, mentions in per_utterance.items():
                text = monologues[slug].utterances.get(order=int(order)).text
                for mention in mentions:
                    start, end = span_offsets(text, mention["text"], mention.get("occurrence", 1))
                    assert text[start:end] == mention["text"]
