"""A bundle's recordings, their timing and the lexicon: written, read back, and refused when bad."""

import pytest

from studies.bundles import BundleError, study_export, study_import
from studies.models import LexiconEntry, Recording, Study, Word
from tests.studies.test_bundles import bundle, edit_manifest, media_files  # noqa: F401

pytestmark = pytest.mark.django_db


def test_the_demo_bundle_brings_its_recordings_aligned(bundle):  # noqa: F811
    study = study_import(directory=bundle)
    recordings = Recording.objects.filter(monologue__study=study)
    assert recordings.count() == 4
    assert {r.status for r in recordings} == {"finished"}
    assert all(r.problems == [] and r.source == "aligner" for r in recordings)
    assert not Word.objects.filter(utterance__monologue__study=study, start_seconds=None).exists()


def test_timing_and_lexicon_travel_with_the_bundle(bundle, tmp_path):  # noqa: F811
    study = study_import(directory=bundle)
    LexiconEntry.objects.create(study=study, word="tobii", pronunciation="T OW1 B IY0")
    word = Word.objects.filter(utterance__monologue__study=study).first()
    Word.objects.filter(pk=word.pk).update(start_seconds=0.05, start_corrected=True)
    exported = tmp_path / "exported"
    study_export(study=study, directory=exported)
    assert (exported / "media" / "timing" / "m1.TextGrid").read_text().count('"words"') == 1
    study.delete()
    again = study_import(directory=exported)
    recording = Recording.objects.get(monologue__study=again, monologue__slug="m1")
    assert recording.source == "textgrid"  # its timing came with it: not aligned again
    first = Word.objects.filter(utterance__monologue=recording.monologue).order_by(
        "utterance__order", "index"
    )[0]
    assert first.start_seconds == pytest.approx(0.05)
    assert list(again.lexicon.values_list("word", "pronunciation")) == [("tobii", "T OW1 B IY0")]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda m: m["monologues"][0].update(recording="media/scene.svg"),
            "monologues[0].recording: scene.svg: the file's content is not a recording",
        ),
        (
            lambda m: m["monologues"][0].update(timing="media/timing/m1.TextGrid"),
            "monologues[0].timing: file 'media/timing/m1.TextGrid'",
        ),
        (
            lambda m: (
                m["monologues"][1].pop("recording")
                and m["monologues"][1].update(timing="media/recordings/m2.m4a")
            ),
            "timing needs the monologue's recording",
        ),
        (
            lambda m: m.update(lexicon=[{"word": "tobii", "pronunciation": "T OH B"}]),
            "lexicon[0]: Not ARPAbet phones of the model: OH",
        ),
        (
            lambda m: m.update(lexicon=[{"word": "two words", "pronunciation": "T UW"}]),
            "lexicon[0]: “two words” is not one word",
        ),
        (lambda m: m.update(lexicon={"tobii": "T OW B IY"}), "lexicon: must be a list"),
    ],
)
def test_bad_recordings_timing_or_lexicon_refuse_the_bundle(bundle, settings, change, message):  # noqa: F811
    edit_manifest(bundle, change)
    with pytest.raises(BundleError) as refused:
        study_import(directory=bundle)
    assert any(message in problem for problem in refused.value.problems), refused.value.problems
    assert (
        not Study.objects.exists() and media_files(settings) == [] and media_files(settings) == []
    )


def test_a_timing_file_that_does_not_fit_refuses_the_bundle(bundle, tmp_path, settings):  # noqa: F811
    study = study_import(directory=bundle)
    exported = tmp_path / "exported"
    study_export(study=study, directory=exported)
    study.delete()
    before = set(media_files(settings))
    grid = exported / "media" / "timing" / "m2.TextGrid"
    grid.write_text(grid.read_text().replace('"together"', '"apart"', 1))
    with pytest.raises(BundleError) as refused:
        study_import(directory=exported)
    assert any(
        "m2.timing" in p and "“apart” where the transcript has “together”" in p
        for p in refused.value.problems
    ), refused.value.problems
    assert not Study.objects.exists() and set(media_files(settings)) == before
