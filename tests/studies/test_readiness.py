"""The readiness check: every rule shows its line where its material is missing, a clean study none."""

import pytest
from django.core.files.base import ContentFile
from django.urls import reverse

from annotator.models import AnnotationSettings, Assignment
from studies.readiness import ERROR, WARNING, Finding, study_readiness
from survey.models import SurveySettings
from tests.factories import AnnotatorFactory, UtteranceFactory
from tests.studies.builder_material import audio, clean_study
from tests.survey.factories import PROLIFIC_CODES

pytestmark = pytest.mark.django_db


def lines(study) -> list[tuple[str, str, str]]:
    return [(f.level, f.message, f.url) for f in study_readiness(study=study)]


def only(study, level: str) -> Finding:
    """Return the study's one finding, asserting it is the only one and of level."""
    findings = study_readiness(study=study)
    assert len(findings) == 1, findings
    assert findings[0].level == level
    return findings[0]


def test_a_clean_study_has_no_finding():
    assert lines(clean_study()) == []


def test_no_scene_is_an_error_linking_to_the_scene_page():
    study = clean_study()
    study.scene.delete()
    study.refresh_from_db()
    finding = only(study, ERROR)
    assert finding.message == "The study has no scene picture."
    assert finding.url == f"/studies/{study.slug}/scene/"


def test_a_scene_without_objects_is_an_error():
    study = clean_study()
    study.scene_objects.all().delete()
    finding = only(study, ERROR)
    assert finding.message == "The scene has no objects to click."
    assert finding.url == f"/studies/{study.slug}/objects/"


def test_an_object_without_a_hotspot_is_an_error():
    study = clean_study()
    study.scene_objects.filter(slug="box").update(polygon=[])
    finding = only(study, ERROR)
    assert finding.message == "Object Box has no hotspot."
    assert finding.url == f"/studies/{study.slug}/objects/"


def test_a_hotspot_outside_the_picture_is_an_error():
    study = clean_study()
    study.scene_objects.filter(slug="box").update(polygon=[[0.6, 0.6], [1.2, 0.6], [0.8, 0.9]])
    assert only(study, ERROR).message == "The hotspot of Box reaches outside the picture."


def test_a_hotspot_too_small_to_tap_is_a_warning():
    study = clean_study()
    tiny = [[0.6, 0.6], [0.62, 0.6], [0.62, 0.62], [0.6, 0.62]]
    study.scene_objects.filter(slug="box").update(polygon=tiny)
    finding = only(study, WARNING)
    assert finding.message.startswith("Box is 8 x 6 px on a 390 px wide phone")
    assert finding.url == f"/studies/{study.slug}/objects/"


def test_overlapping_hotspots_are_a_warning():
    study = clean_study()
    study.scene_objects.filter(slug="box").update(
        polygon=[[0.2, 0.2], [0.4, 0.2], [0.4, 0.4], [0.2, 0.4]]
    )
    assert only(study, WARNING).message.startswith("Ball and Box overlap")


def test_an_utterance_without_audio_is_an_error():
    study = clean_study()
    utterance = study.monologues.get(slug="m2").utterances.get(order=2)
    utterance.audio = ""
    utterance.save()
    finding = only(study, ERROR)
    assert finding.message == "Utterance 2 of Monologue 2 has no audio."
    assert finding.url == f"/studies/{study.slug}/monologues/"


def test_audio_whose_duration_cannot_be_read_is_an_error():
    study = clean_study()
    utterance = study.monologues.get(slug="m1").utterances.get(order=1)
    utterance.audio = ContentFile(b"not a recording at all", name="broken.mp3")
    utterance.save()
    finding = only(study, ERROR)
    assert finding.message.startswith(
        "Utterance 1 of Monologue 1: the duration of its audio cannot be read"
    )


def test_a_study_without_a_distractor_is_an_error():
    study = clean_study()
    study.distractors.all().delete()
    finding = only(study, ERROR)
    assert finding.message == "The attention check needs at least one distractor scene."
    assert finding.url == f"/studies/{study.slug}/distractors/"


def test_a_study_without_consent_text_is_an_error():
    study = clean_study(consent_text="  ")
    finding = only(study, ERROR)
    assert finding.message == "The study has no consent text for participants."
    assert finding.url == f"/studies/{study.slug}/edit/"


def test_missing_guidelines_are_a_warning():
    study = clean_study()
    study.guidelines = ""
    study.save()
    finding = only(study, WARNING)
    assert finding.message == "The study has no annotation guidelines for annotators."
    assert finding.url == f"/studies/{study.slug}/edit/"


def test_monologues_of_unequal_length_are_a_warning():
    study = clean_study()
    monologue = study.monologues.get(slug="m2")
    UtteranceFactory(monologue=monologue, order=3, audio=audio("m2u3.mp3"))
    finding = only(study, WARNING)
    assert finding.message.startswith(
        "The monologues differ in length (Monologue 1 2, Monologue 2 3 utterances)"
    )


def set_prolific(study, **fields) -> None:
    SurveySettings.objects.filter(study=study).update(**fields)
    study.refresh_from_db()


SETTINGS_URL = "/survey/{}/settings/"


def test_a_study_without_settings_has_the_prolific_entry_on_without_codes():
    study = clean_study()
    SurveySettings.objects.filter(study=study).delete()
    study.refresh_from_db()
    finding = only(study, ERROR)
    assert finding.message == (
        "Prolific participants would be refused: the Prolific entry is on without its completion "
        "codes (missing: completed, failed the attention check, technical problem). Set them "
        "under Survey settings, or clear the Prolific completion URL if the study does not "
        "recruit on Prolific."
    )
    assert finding.url == SETTINGS_URL.format(study.slug)


@pytest.mark.parametrize(
    ("field", "name"),
    [
        ("prolific_code_valid", "completed"),
        ("prolific_code_excluded", "failed the attention check"),
        ("prolific_code_technical", "technical problem"),
    ],
)
def test_each_missing_prolific_code_is_an_error_naming_it(field, name):
    study = clean_study()
    set_prolific(study, **{field: ""})
    finding = only(study, ERROR)
    assert f"(missing: {name})." in finding.message
    assert finding.url == SETTINGS_URL.format(study.slug)


def test_the_prolific_entry_off_needs_no_codes():
    study = clean_study()
    set_prolific(
        study,
        prolific_completion_url="",
        prolific_code_valid="",
        prolific_code_excluded="",
        prolific_code_technical="",
    )
    assert lines(study) == []


def test_prolific_chosen_without_a_completion_url_is_an_error():
    study = clean_study()
    set_prolific(study, prolific_completion_url="", prolific_code_excluded="")
    assert only(study, ERROR).message == (
        "Prolific is set up without a completion URL to send people back to."
    )


def test_a_target_of_zero_per_cell_is_an_error():
    study = clean_study()
    # The database refuses a target of 0; settings held in memory are checked all the same.
    study.survey_settings = SurveySettings(study=study, target_per_cell=0, **PROLIFIC_CODES)
    finding = only(study, ERROR)
    assert finding.message == "Every cell has a target of 0: no participant would be assigned."


def test_explicit_assignment_with_nothing_assigned_is_an_error():
    study = clean_study()
    AnnotationSettings.objects.create(
        study=study, assignment_mode=AnnotationSettings.AssignmentMode.EXPLICIT
    )
    finding = only(study, ERROR)
    assert finding.message.startswith("Annotators get only the monologues assigned to them")
    assert finding.url == reverse("annotator:manage", args=[study.slug])
    Assignment.objects.create(annotator=AnnotatorFactory(), monologue=study.monologues.first())
    assert lines(study) == []


def test_errors_come_before_warnings():
    study = clean_study(consent_text="")
    study.guidelines = ""
    study.save()
    assert [f.level for f in study_readiness(study=study)] == [ERROR, WARNING]


def test_the_sound_check_counts_its_recordings(tmp_path, monkeypatch):
    study = clean_study()
    set_prolific(study, audio_check=True)
    assert lines(study) == []
    for word in ("apple", "river", "candle", "window"):
        (tmp_path / f"{word}.ogg").write_bytes(b"OggS")
    (tmp_path / "apple.mp3").write_bytes(b"ID3")
    monkeypatch.setattr("survey.audio.AUDIO_CHECK_FOLDER", tmp_path)
    finding = only(study, ERROR)
    assert finding.message == (
        "The sound check is on, but 3 of its 8 recordings are missing (river.mp3, candle.mp3, "
        "window.mp3): make them with survey/audio_check/make-audio.sh, or turn the sound check "
        "off under Survey settings."
    )
    assert finding.url == SETTINGS_URL.format(study.slug)
    set_prolific(study, audio_check=False)
    assert lines(study) == []
