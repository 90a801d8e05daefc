"""The builder's pages for a study as a whole: new, texts with their preview, duplicate, bundles."""

import io
import json
import shutil
import zipfile
from pathlib import Path

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile
from django.test import Client
from django.urls import reverse

from annotator.models import AnnotationSettings, Mention
from studies import bundle_zip
from studies.builder import forms
from studies.bundles import study_to_dict
from studies.management.commands.seed_demo import DEMO_BUNDLE
from studies.markdown import markdown_render
from studies.models import Study, StudyChange
from survey.models import Participant, SurveySettings
from tests.factories import AnnotatorFactory, StudyFactory

pytestmark = pytest.mark.django_db

NEW = {
    "slug": "my-study",
    "title": "My study",
    "description": "What it is about.",
    "consent_text": "# Consent\n\nYou may **stop** at any time.",
    "guidelines": "- Underline every *it*.",
}


def media_files(settings) -> list[Path]:
    root = Path(settings.MEDIA_ROOT)
    return sorted(p for p in root.rglob("*") if p.is_file()) if root.exists() else []


def problems_on(response) -> list[str]:
    return [str(e) for errors in response.context["form"].errors.values() for e in errors]


# --- who may open the pages -------------------------------------------------------------------


@pytest.mark.parametrize(
    "url",
    [
        "/studies/new/",
        "/studies/import/",
        "/studies/ofai-tube/edit/",
        "/studies/ofai-tube/duplicate/",
        "/studies/ofai-tube/bundle.zip",
    ],
)
def test_only_researchers_open_the_builder_pages(client, demo_study, rclient, url):
    assert client.get(url).status_code == 302  # anonymous: to the login page
    client.force_login(AnnotatorFactory())
    assert client.get(url).status_code == 403
    assert rclient.get(url).status_code == 200


def test_the_preview_is_for_researchers_and_posts_only(client, rclient):
    url = reverse("study-markdown-preview")
    assert client.post(url, {"text": "x"}).status_code == 302
    client.force_login(AnnotatorFactory())
    assert client.post(url, {"text": "x"}).status_code == 403
    assert rclient.get(url).status_code == 405


# --- new study ----------------------------------------------------------------------------------


def test_a_new_study_is_a_draft_with_its_texts(rclient):
    response = rclient.post(reverse("study-new"), NEW)
    assert response.status_code == 302
    study = Study.objects.get(slug="my-study")
    assert response["Location"] == f"/studies/{study.slug}/"
    assert study.status == Study.DRAFT
    assert {key: getattr(study, key) for key in NEW} == NEW


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"slug": "My Study"}, "A slug may hold only a-z, 0-9 and single '-' or '_' between them."),
        ({"slug": "-x"}, "A slug may hold only a-z, 0-9 and single '-' or '_' between them."),
        ({"slug": "taken"}, "A study with slug 'taken' already exists."),
        ({"slug": "new"}, "'new' names a page of the study builder; choose another slug."),
        ({"slug": "x" * 51}, "Ensure this value has at most 50 characters (it has 51)."),
        ({"title": ""}, "This field is required."),
        ({"title": "t" * 201}, "Ensure this value has at most 200 characters (it has 201)."),
        ({"consent_text": "a\x00b"}, "Null characters are not allowed."),
    ],
    ids=[
        "upper-case",
        "leading-dash",
        "taken",
        "reserved",
        "long-slug",
        "no-title",
        "long-title",
        "nul",
    ],
)
def test_a_bad_new_study_is_refused_with_a_message_and_nothing_written(rclient, change, message):
    StudyFactory(slug="taken")
    response = rclient.post(reverse("study-new"), {**NEW, **change})
    assert response.status_code == 400
    assert message in problems_on(response)
    assert message in response.content.decode().replace("&#x27;", "'")
    assert not Study.objects.filter(slug=NEW["slug"]).exists()
    assert Study.objects.count() == 1


# --- texts and their preview ------------------------------------------------------------------


def test_editing_the_texts_saves_them_and_records_the_change(rclient, researcher, demo_study):
    data = {k: v for k, v in NEW.items() if k != "slug"}
    response = rclient.post(reverse("study-edit", args=[demo_study.slug]), data, follow=True)
    assert "Saved." in response.content.decode()
    demo_study.refresh_from_db()
    assert demo_study.slug == "ofai-tube" and demo_study.consent_text == NEW["consent_text"]
    change = StudyChange.objects.get(study=demo_study)
    assert change.user == researcher
    assert change.what == "Edited the title, description, consent text, annotation guidelines"


def test_saving_unchanged_texts_records_nothing(rclient, demo_study):
    data = {
        k: getattr(demo_study, k) for k in ("title", "description", "consent_text", "guidelines")
    }
    response = rclient.post(reverse("study-edit", args=[demo_study.slug]), data, follow=True)
    assert "Nothing changed." in response.content.decode()
    assert not StudyChange.objects.exists()


def test_a_bad_edit_is_refused_and_changes_nothing(rclient, demo_study):
    before = study_to_dict(demo_study)
    data = {"title": "", "description": "new", "consent_text": "new", "guidelines": ""}
    response = rclient.post(reverse("study-edit", args=[demo_study.slug]), data)
    assert response.status_code == 400
    assert problems_on(response) == ["This field is required."]
    demo_study.refresh_from_db()
    assert study_to_dict(demo_study) == before
    assert not StudyChange.objects.exists()


def test_the_edit_page_shows_each_text_rendered_beside_it(rclient, demo_study):
    demo_study.guidelines = "## Mentions\n\nUnderline **it**."
    demo_study.save()
    html = rclient.get(reverse("study-edit", args=[demo_study.slug])).content.decode()
    assert 'data-markdown-preview="/studies/markdown-preview/"' in html
    assert 'data-preview-for="id_guidelines"' in html
    assert "<h4>Mentions</h4>\n<p>Underline <strong>it</strong>.</p>" in html


def test_the_preview_renders_as_the_participants_and_annotators_pages_do(
    rclient, demo_study, researcher
):
    text = "# Welcome\n\nPlease <b>read</b> [this](https://example.org) & *agree*.\n\n<script>x</script>"
    demo_study.consent_text = text
    demo_study.guidelines = text
    demo_study.save()
    preview = rclient.post(reverse("study-markdown-preview"), {"text": text}).json()["html"]
    assert preview == markdown_render(text)
    assert "<h3>Welcome</h3>" in preview
    assert "&lt;b&gt;read&lt;/b&gt;" in preview and "&lt;script&gt;" in preview
    assert '<a href="https://example.org" target="_blank" rel="noopener noreferrer">' in preview
    # The participants' consent page and the annotators' guidelines hold the very same HTML.
    consent = Client().get(reverse("survey:entry", args=[demo_study.slug])).content.decode()
    assert preview in consent
    annotator = AnnotatorFactory()
    client = Client()
    client.force_login(annotator)
    progress = client.get(reverse("annotator:progress", args=[demo_study.slug]))
    assert preview in progress.content.decode()


def test_the_preview_refuses_a_text_with_a_nul(rclient):
    response = rclient.post(reverse("study-markdown-preview"), {"text": "a\x00b"})
    assert response.status_code == 400
    assert response.json() == {"problems": ["Null characters are not allowed."]}


def test_links_with_scripts_are_not_rendered_as_links():
    html = markdown_render("[a](javascript:alert(1)) [b](data:text/html,x) ![c](/x.png)")
    assert "href" not in html.replace('href="/x.png"', "") and "<img" not in html


# --- duplicate -----------------------------------------------------------------------------------


def test_duplicating_copies_the_material_and_settings_but_no_data(rclient, seeded_demo, settings):
    demo = seeded_demo
    SurveySettings.objects.filter(study=demo).update(target_per_cell=7, memorise_seconds=9)
    AnnotationSettings.objects.update_or_create(study=demo, defaults={"max_topics": 3})
    assert Participant.objects.filter(study=demo).exists()
    assert Mention.objects.filter(utterance__monologue__study=demo).exists()

    response = rclient.post(
        reverse("study-duplicate", args=[demo.slug]), {"slug": "tube-2", "title": "Tube again"}
    )

    assert response.status_code == 302 and response["Location"] == "/studies/tube-2/"
    copy = Study.objects.get(slug="tube-2")
    assert copy.title == "Tube again" and copy.status == Study.DRAFT
    original, copied = study_to_dict(demo), study_to_dict(copy)
    original["study"].update(slug="tube-2", title="Tube again")
    assert copied == original
    assert not Participant.objects.filter(study=copy).exists()
    assert not Mention.objects.filter(utterance__monologue__study=copy).exists()
    assert SurveySettings.objects.get(study=copy).target_per_cell == 7
    assert SurveySettings.objects.get(study=copy).memorise_seconds == 9
    assert AnnotationSettings.objects.get(study=copy).max_topics == 3
    # Every file is a copy of its own, under the new study's folder, with the same bytes.
    pairs = [(demo.scene.image, copy.scene.image)]
    for old, new in zip(
        demo.monologues.order_by("order"), copy.monologues.order_by("order"), strict=True
    ):
        pairs += [
            (a.audio, b.audio)
            for a, b in zip(
                old.utterances.order_by("order"), new.utterances.order_by("order"), strict=True
            )
        ]
    for old, new in pairs:
        assert new.name.startswith("studies/tube-2/") and new.name != old.name
        assert new.read() == old.read()


def test_duplicating_to_a_taken_slug_is_refused_and_writes_nothing(rclient, demo_study, settings):
    files = media_files(settings)
    response = rclient.post(
        reverse("study-duplicate", args=[demo_study.slug]),
        {"slug": "ofai-tube", "title": "Again"},
    )
    assert response.status_code == 400
    assert problems_on(response) == ["A study with slug 'ofai-tube' already exists."]
    assert Study.objects.count() == 1 and media_files(settings) == files


def test_the_duplicate_page_suggests_a_slug(rclient, demo_study):
    html = rclient.get(reverse("study-duplicate", args=[demo_study.slug])).content.decode()
    assert 'value="ofai-tube-copy"' in html


# --- bundles as .zip files ---------------------------------------------------------------------


def zipped(folder: Path, *, prefix: str = "") -> bytes:
    stream = io.BytesIO()
    with zipfile.ZipFile(stream, "w") as archive:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                archive.write(path, prefix + path.relative_to(folder).as_posix())
    return stream.getvalue()


def upload(rclient, data: bytes, slug: str = "", name: str = "bundle.zip"):
    return rclient.post(
        reverse("study-bundle-import"),
        {"bundle": SimpleUploadedFile(name, data, content_type="application/zip"), "slug": slug},
    )


def page_problems(response) -> list[str]:
    return list(response.context["problems"])


def test_the_downloaded_bundle_imports_again_as_an_equal_study(rclient, demo_study):
    response = rclient.get(reverse("study-bundle-export", args=[demo_study.slug]))
    assert response["Content-Type"] == "application/zip"
    assert response["Content-Disposition"] == 'attachment; filename="ofai-tube-bundle.zip"'
    data = b"".join(response.streaming_content)
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        names = set(archive.namelist())
    assert "study.json" in names and "media/scene.svg" in names

    response = upload(rclient, data, slug="tube-again")

    assert response.status_code == 302 and response["Location"] == "/studies/tube-again/"
    again = Study.objects.get(slug="tube-again")
    expected = study_to_dict(demo_study)
    expected["study"]["slug"] = "tube-again"
    assert study_to_dict(again) == expected
    assert again.scene.image.read() == demo_study.scene.image.read()


def test_a_zipped_bundle_folder_imports_too(rclient):
    response = upload(rclient, zipped(DEMO_BUNDLE, prefix="ofai-tube/"))
    assert response.status_code == 302
    assert Study.objects.filter(slug="ofai-tube").exists()


def bad_bundle(folder: Path) -> bytes:
    """Return the demo's bundle zipped with two faults: a colour "red" and a missing audio file."""
    bundle = folder / "bundle"
    shutil.copytree(DEMO_BUNDLE, bundle)
    manifest = json.loads((bundle / "study.json").read_text())
    manifest["objects"][0]["colour"] = "red"
    manifest["monologues"][0]["utterances"][0]["audio"] = "media/missing.mp3"
    (bundle / "study.json").write_text(json.dumps(manifest))
    return zipped(bundle)


def test_every_problem_of_a_bad_bundle_is_listed_and_nothing_is_written(
    rclient, tmp_path, settings
):
    response = upload(rclient, bad_bundle(tmp_path))

    assert response.status_code == 400
    problems = page_problems(response)
    assert len(problems) == 2
    assert "'red' is not a colour of the form #rrggbb" in problems[0]
    assert "'media/missing.mp3' is missing from the bundle" in problems[1]
    html = response.content.decode()
    assert "2 problems in the bundle; nothing was imported" in html
    assert not Study.objects.exists() and media_files(settings) == []


def members(entries: list[tuple[zipfile.ZipInfo | str, bytes]]) -> bytes:
    stream = io.BytesIO()
    with zipfile.ZipFile(stream, "w") as archive:
        for info, data in entries:
            archive.writestr(info, data)
    return stream.getvalue()


def symlink(name: str, target: str) -> tuple[zipfile.ZipInfo, bytes]:
    info = zipfile.ZipInfo(name)
    info.external_attr = (0o120777 << 16) | 0
    return info, target.encode()


@pytest.mark.parametrize(
    ("data", "problem"),
    [
        (b"not a zip at all", "The upload is not a readable .zip file"),
        (members([("../evil.txt", b"x")]), "'../evil.txt': the path climbs out of the bundle"),
        (members([("/etc/evil", b"x")]), "'/etc/evil': an absolute path"),
        (members([symlink("study.json", "/etc/passwd")]), "'study.json': a symbolic link"),
        (members([("media/a.svg", b"<svg/>")]), "The .zip has no study.json at its top level"),
        (
            members([("media/x", b"x"), ("media/x/y", b"y")]),
            "'media/x/y': the .zip holds a file and a folder of the same name on this path",
        ),
        (
            members([("media/x/y", b"y"), ("media/x", b"x")]),
            "'media/x': the .zip holds a file and a folder of the same name on this path",
        ),
        (
            members([("media/x", b"x"), ("media/x/", b"")]),
            "'media/x/': the .zip holds a file and a folder of the same name on this path",
        ),
    ],
    ids=[
        "not-zip",
        "dot-dot",
        "absolute",
        "symlink",
        "no-manifest",
        "file-then-folder",
        "folder-then-file",
        "file-then-folder-entry",
    ],
)
def test_a_hostile_zip_is_refused_and_writes_nothing(rclient, settings, data, problem):
    response = upload(rclient, data)
    assert response.status_code == 400
    assert any(problem in line for line in page_problems(response)), page_problems(response)
    assert not Study.objects.exists() and media_files(settings) == []


def test_a_zip_with_too_many_members_is_refused(rclient, monkeypatch):
    monkeypatch.setattr(bundle_zip, "MAX_MEMBERS", 3)
    response = upload(rclient, members([(f"f{i}", b"") for i in range(4)]))
    assert page_problems(response) == ["The .zip holds 4 members; at most 3 are accepted."]


def test_a_zip_bomb_is_refused_by_its_declared_and_its_real_size(rclient, monkeypatch):
    monkeypatch.setattr(bundle_zip, "MAX_UNPACKED_BYTES", 2 * 2**20)
    stream = io.BytesIO()
    with zipfile.ZipFile(stream, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("study.json", bytes(3 * 2**20))
    data = stream.getvalue()
    assert len(data) < 10_000
    response = upload(rclient, data)
    assert page_problems(response) == ["The .zip unpacks to 3 MB; at most 2 MB are accepted."]
    # A member that lies about its size in both headers is stopped by the bytes it inflates to.
    lying = data.replace((3 * 2**20).to_bytes(4, "little"), (1000).to_bytes(4, "little"))
    response = upload(rclient, lying)
    assert response.status_code == 400
    assert "'study.json'" in page_problems(response)[0]
    assert not Study.objects.exists()


def test_a_zip_larger_than_the_cap_is_refused_before_it_is_opened(rclient, monkeypatch):
    monkeypatch.setattr(forms, "MAX_ZIP_BYTES", 10)
    response = upload(rclient, b"x" * 11)
    assert response.status_code == 400
    assert problems_on(response) == ["The file is larger than 0 MB; nothing was imported."]


def test_importing_under_a_taken_slug_is_refused(rclient, demo_study):
    response = upload(rclient, zipped(DEMO_BUNDLE), slug="ofai-tube")
    assert problems_on(response) == ["A study with slug 'ofai-tube' already exists."]
    assert Study.objects.count() == 1
