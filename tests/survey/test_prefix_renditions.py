"""Prefixes cut by the server: a cell's own rendition, cut once, served as its only file."""

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from studies import prefixes
from studies.audio import stored_audio_duration
from studies.media import probe
from studies.models import ProbePoint, Recording, Word
from studies.readiness import ERROR, study_readiness
from studies.steps import monologue_steps
from survey.models import Cell
from survey.services.cells import cell_rendition_ensure, cells_sync
from tests.studies.timed import timed_recording
from tests.survey.factories import SurveySettingsFactory, Walker

pytestmark = pytest.mark.django_db

# The example of the protocol: "And insert it| in at the yellow-green connection here."
INSERT_IT = len("And insert it")


@pytest.fixture
def cut_study(demo_study):
    """Return the demo with a probe point after "insert it" in m1's second utterance, timed."""
    m1 = demo_study.monologues.get(slug="m1")
    ProbePoint.objects.create(utterance=m1.utterances.get(order=2), offset=INSERT_IT)
    timed_recording(m1)
    SurveySettingsFactory(study=demo_study, memorise_seconds=1, replay_policy="once")
    cells_sync(study=demo_study)
    return demo_study


def boundary(study, prefix: int) -> float:
    """Return where step prefix of m1 ends: its last word's end in the recording."""
    step = monologue_steps(monologue=study.monologues.get(slug="m1"))[prefix - 1]
    return (
        Word.objects.filter(utterance_id=step.utterance_id, char_start__lt=step.end)
        .order_by("-index")
        .first()
        .end_seconds
    )


def listening_walker(study, prefix: int) -> Walker:
    Cell.objects.filter(study=study).exclude(monologue__slug="m1", prefix=prefix).update(
        active=False
    )
    walker = Walker(study)
    assert walker.consent().status_code == 302
    assert walker.memorise().status_code == 302
    return walker


def tracks(html: str) -> list[dict]:
    found = re.search(r'<script id="survey-audio" type="application/json">(.*?)</script>', html)
    return json.loads(found.group(1))


def test_cells_are_steps_and_last_until_the_steps_last_word(cut_study):
    m1 = cut_study.monologues.get(slug="m1")
    cells = Cell.objects.filter(monologue=m1, active=True).order_by("prefix")
    assert [c.prefix for c in cells] == [1, 2, 3, 4, 5]
    assert cells[1].audio_seconds == pytest.approx(boundary(cut_study, 2))
    # The other monologues keep one step per utterance.
    assert Cell.objects.filter(study=cut_study, monologue__slug="m2", active=True).count() == 4


def test_a_participant_is_served_exactly_the_prefix_and_never_more(cut_study, tmp_path):
    walker = listening_walker(cut_study, prefix=2)
    html = walker.client.get(walker.url("listen")).content.decode()
    [track] = tracks(html)
    assert track["utterance"] == 2 and len(track["sources"]) == 1
    assert "recordings/" not in html and ".wav" not in html
    response = walker.client.get(track["url"])
    assert response.status_code == 200 and response["Content-Type"] == "audio/mp4"
    assert response["Cache-Control"] == "no-store"
    served = tmp_path / "served.m4a"
    served.write_bytes(b"".join(response.streaming_content))
    assert probe(served).duration == pytest.approx(boundary(cut_study, 2), abs=0.03)
    # Safari plays nothing it cannot fetch in parts: the first two bytes come as a 206.
    part = walker.client.get(track["url"], headers={"Range": "bytes=0-1"})
    assert part.status_code == 206 and part["Cache-Control"] == "no-store"
    assert b"".join(part.streaming_content) == served.read_bytes()[:2]
    # The utterance files say more than the prefix: none is served for this cell.
    u2 = track["url"].replace("/2/0.m4a", "/2/0.ogg")
    assert walker.client.get(u2).status_code == 404
    u1 = track["url"].replace("/2/0.m4a", "/1/0.ogg")
    assert walker.client.get(u1).status_code == 404
    # Nor through the public media view.
    cell = Cell.objects.get(pk=walker.refresh().cell_id)
    assert cell.media.name.startswith(f"{prefixes.PREFIX_FOLDER}/")
    assert walker.client.get(f"/media/{cell.media.name}").status_code == 404


def test_the_rendition_is_cut_once_per_cell_and_again_when_the_boundary_moves(
    cut_study, monkeypatch
):
    calls = []
    real = prefixes.cut

    def counting(*args, **kwargs):
        calls.append(kwargs["end"])
        return real(*args, **kwargs)

    monkeypatch.setattr(prefixes, "cut", counting)
    cell = Cell.objects.get(study=cut_study, monologue__slug="m1", prefix=2)
    first = cell_rendition_ensure(cell=cell)
    again = cell_rendition_ensure(cell=Cell.objects.get(pk=cell.pk))
    assert len(calls) == 1 and again.media.name == first.media.name
    # A corrected boundary makes another rendition, which replaces the old one.
    m1 = cut_study.monologues.get(slug="m1")
    last = Word.objects.get(utterance__monologue=m1, utterance__order=2, char_end=INSERT_IT)
    Word.objects.filter(pk=last.pk).update(end_seconds=last.end_seconds + 0.1)
    moved = cell_rendition_ensure(cell=Cell.objects.get(pk=cell.pk))
    assert calls == [pytest.approx(calls[0]), pytest.approx(calls[0] + 0.1)]
    assert moved.media_key != first.media_key
    assert moved.audio_seconds == pytest.approx(calls[1], abs=0.03)


def test_without_inner_probe_points_the_utterance_files_play_as_before(demo_study):
    timed_recording(demo_study.monologues.get(slug="m1"))
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    cells_sync(study=demo_study)
    walker = listening_walker(demo_study, prefix=2)
    html = walker.client.get(walker.url("listen")).content.decode()
    assert [t["utterance"] for t in tracks(html)] == [1, 2]
    assert not Cell.objects.exclude(media="").exists()
    # The listening time is the files', not the recording's (whose pauses make it longer).
    m1 = demo_study.monologues.get(slug="m1")
    files = sum(stored_audio_duration(u.audio) for u in m1.utterances.filter(order__lte=2))
    cell = Cell.objects.get(study=demo_study, monologue=m1, prefix=2, question_order="")
    assert cell.audio_seconds == pytest.approx(files, abs=0.001)


def test_an_inner_probe_point_without_a_recording_plays_nothing(demo_study):
    m1 = demo_study.monologues.get(slug="m1")
    Recording.objects.filter(monologue=m1).delete()
    ProbePoint.objects.create(utterance=m1.utterances.get(order=2), offset=INSERT_IT)
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    cells_sync(study=demo_study)
    walker = listening_walker(demo_study, prefix=3)
    html = walker.client.get(walker.url("listen")).content.decode()
    assert tracks(html) == []
    url = walker.url("listen-audio", 2, "0.ogg")
    assert walker.client.get(url).status_code == 404


def test_the_second_demo_plays_its_prefix_that_ends_after_fill_it(seeded_demo, tmp_path):
    study = seeded_demo.__class__.objects.get(slug="tea-kitchen")
    m1 = study.monologues.get(slug="m1")
    assert m1.recording.status == "finished" and m1.recording.kind == "audio"
    assert [e.level for e in study_readiness(study=study) if e.level == ERROR] == []
    steps = monologue_steps(monologue=m1)
    assert [s.words for s in steps[:2]] == ["Take the kettle and fill it", "with water."]
    cell = Cell.objects.get(study=study, monologue=m1, prefix=1, question_order="")
    cut = cell_rendition_ensure(cell=cell)
    it = Word.objects.get(utterance__monologue=m1, utterance__order=1, text="it")
    path = tmp_path / "prefix.m4a"
    with cut.media.open("rb") as stored:
        path.write_bytes(stored.read())
    # It ends where "it" ends in the joined recording, before "with water".
    assert probe(path).duration == pytest.approx(it.end_seconds, abs=0.03)
    assert cut.audio_seconds == pytest.approx(it.end_seconds, abs=0.03)


def test_the_dashboard_says_after_which_words_a_cell_inside_an_utterance_ends(cut_study, rclient):
    from django.urls import reverse

    from studies.memberships import study_owner_give
    from tests.factories import ResearcherFactory

    owner = ResearcherFactory()
    study_owner_give(study=cut_study, owner=owner)
    rclient.force_login(owner)
    page = rclient.get(reverse("survey:dashboard", args=[cut_study.slug])).content.decode()
    assert 'm1 prefix 2 <span class="muted">(ends “…And insert it”)</span>' in page
    assert 'm1 prefix 3 <span class="muted">(ends “…yellow-green connection here.”)</span>' in page
    assert "m2 prefix 1</td>" in page


def webm_video(wav: bytes) -> bytes:
    """Return a small WebM video (VP8, Opus) of a test pattern with the sound of wav."""
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is None:
        pytest.skip("ffmpeg is not installed (apt-get install ffmpeg): it makes the test video")
    with tempfile.TemporaryDirectory() as folder:
        sound, out = Path(folder, "in.wav"), Path(folder, "out.webm")
        sound.write_bytes(wav)
        command = [
            ffmpeg, "-nostdin", "-loglevel", "error", "-f", "lavfi",
            "-i", "testsrc=size=64x48:rate=10", "-i", str(sound), "-shortest",
            "-c:v", "libvpx", "-c:a", "libopus", str(out),
        ]  # fmt: skip
        subprocess.run(command, check=True, capture_output=True)
        return out.read_bytes()


def test_a_video_recording_gives_each_cell_a_video_that_ends_with_its_prefix(demo_study, tmp_path):
    m1 = demo_study.monologues.get(slug="m1")
    ProbePoint.objects.create(utterance=m1.utterances.get(order=2), offset=INSERT_IT)
    timed_recording(m1, video=webm_video)
    SurveySettingsFactory(study=demo_study, memorise_seconds=1)
    cells_sync(study=demo_study)
    walker = listening_walker(demo_study, prefix=2)
    [track] = tracks(walker.client.get(walker.url("listen")).content.decode())
    assert track["url"].endswith("/2/0.mp4") and track["sources"][0]["type"] == "video/mp4"
    response = walker.client.get(track["url"])
    assert response.status_code == 200 and response["Content-Type"] == "video/mp4"
    served = tmp_path / "served.mp4"
    served.write_bytes(b"".join(response.streaming_content))
    info = probe(served)
    assert info.kind == "video" and info.has_audio
    assert info.duration == pytest.approx(boundary(demo_study, 2), abs=0.12)
