"""The demo's recordings: each fits its own transcript, and none fits another monologue's."""

import json

import pytest

from studies import aligner, media
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.pronunciations import pronunciations_of
from studies.transcript import tokenise

MANIFEST = json.loads((DEMO_BUNDLE / "study.json").read_text(encoding="utf-8"))
MONOLOGUES = {m["slug"]: m for m in MANIFEST["monologues"]}


@pytest.fixture(scope="module")
def recordings():
    return {
        slug: media.decode_audio(DEMO_BUNDLE / m["recording"]) for slug, m in MONOLOGUES.items()
    }


def _problems(samples, slug):
    words = [t.text for u in MONOLOGUES[slug]["utterances"] for t in tokenise(u["text"])]
    try:
        result = aligner.align(samples, words)
    except aligner.AlignmentError as error:
        return [str(error)]
    phones = [len(pronunciations_of(w, {})[0].split()) for w in words]
    return aligner.fit_problems(result, samples, phones)


@pytest.mark.parametrize("recording", sorted(MONOLOGUES))
def test_every_wrong_transcript_is_caught_and_the_right_one_is_not(recordings, recording):
    assert _problems(recordings[recording], recording) == []
    for transcript in sorted(set(MONOLOGUES) - {recording}):
        assert _problems(recordings[recording], transcript), (recording, transcript)
