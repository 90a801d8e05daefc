"""Referring forms in the app: read from the annotations, exported as forms.csv, given to runs."""

import json
import subprocess
import sys
from io import StringIO
from pathlib import Path

import pytest
from django.core.management import call_command
from django.test import Client

from annotator.demo import demo_annotations, span_offsets
from modeling.engine.forms import FORMS, form_of
from modeling.engine.io import forms_csv, read_forms
from modeling.models import ModelRun
from modeling.selectors import forms_table
from studies.models import Study
from studies.steps import step_of_offset, study_steps

ROOT = Path(__file__).resolve().parents[2]
DEMOS = ("ofai-tube", "tea-kitchen")


def _run(*args) -> str:
    out = StringIO()
    call_command(*args, stdout=out)
    return out.getvalue()


def _marked_by_all(slug: str) -> dict[tuple[str, int, str, int], str]:
    """Return each demo span that all of its annotators marked for an object, with its text."""
    study = Study.objects.get(slug=slug)
    texts = {
        (u.monologue.slug, u.order): u.text
        for u in study.monologues.all()
        for u in u.utterances.select_related("monologue")
    }
    marked: dict[tuple, set] = {}
    annotators = demo_annotations(slug)
    for annotator, monologues in annotators.items():
        for monologue, utterances in monologues.items():
            for order, mentions in utterances.items():
                for mention in mentions:
                    text = texts[(monologue, int(order))]
                    start, _ = span_offsets(text, mention["text"], mention.get("occurrence", 1))
                    for obj in mention["objects"]:
                        key = (monologue, int(order), obj, start, mention["text"])
                        marked.setdefault(key, set()).add(annotator)
    return {key[:4]: key[4] for key, who in marked.items() if len(who) == len(annotators)}


@pytest.mark.django_db
@pytest.mark.parametrize("slug", DEMOS)
def test_every_mention_of_the_demo_studies_gets_a_form(seeded_demo, slug):
    study = Study.objects.get(slug=slug)
    table = forms_table(study=study, source="mean")
    assert set(table["form"]) <= set(FORMS)
    everyone = _marked_by_all(slug)
    assert everyone, "the demo has spans every annotator marked"
    counted = {}
    for row in table.itertuples():
        counted.setdefault((row.monologue, row.utterance, row.object), []).append(row.form)
    # With probe points inside utterances (tea-kitchen) an expression counts in the step its
    # span ends in.
    steps = study_steps(study=study)
    for (monologue, order, obj, start), text in everyone.items():
        step = step_of_offset(steps[monologue], order, start + len(text))
        assert form_of(text) in counted[(monologue, step, obj)], (monologue, order, obj, text)
    assert table["monologue"].nunique() >= 2


@pytest.mark.django_db
def test_forms_csv_downloads_and_round_trips_byte_for_byte(seeded_demo, researcher, tmp_path):
    client = Client()
    client.force_login(researcher)
    for source in ("gold", "mean"):
        page = client.get(f"/modeling/{seeded_demo.slug}/export/forms.csv?source={source}")
        assert page.status_code == 200
        assert page["Content-Type"] == "text/csv; charset=utf-8"
        assert page.content.startswith(b"monologue,utterance,object,form\n")
        path = tmp_path / f"forms-{source}.csv"
        path.write_bytes(page.content)
        assert forms_csv(read_forms(path)).encode("utf-8") == page.content
    _run("export_engine_data", seeded_demo.slug, str(tmp_path / "export"))
    assert (tmp_path / "export" / "forms.csv").read_bytes() == (
        tmp_path / "forms-gold.csv"
    ).read_bytes()


@pytest.mark.django_db
def test_an_adjudicated_status_decides_whether_an_object_is_mentioned(seeded_demo, researcher):
    from annotator.models import Adjudication

    before = forms_table(study=seeded_demo, source="gold")
    first = before.iloc[0]
    utterance = seeded_demo.monologues.get(slug=first["monologue"]).utterances.get(
        order=first["utterance"]
    )
    scene_object = seeded_demo.scene_objects.get(slug=first["object"])
    Adjudication.objects.filter(utterance=utterance, scene_object=scene_object).update(
        is_current=False
    )
    Adjudication.objects.create(
        utterance=utterance, scene_object=scene_object, status="N", decided_by=researcher
    )
    after = forms_table(study=seeded_demo, source="gold")
    key = ["monologue", "utterance", "object"]
    gone = (after[key] == first[key].to_numpy()).all(axis=1)
    assert not gone.any()
    assert len(after) < len(before)
    # The annotators' own table ignores adjudications.
    assert len(forms_table(study=seeded_demo, source="mean")) >= len(before)


@pytest.mark.django_db
def test_the_run_equals_the_command_line_with_forms(seeded_demo, tmp_path):
    """evaluate_study on a study with mentions equals evaluate --forms on its export."""
    _run("evaluate_study", seeded_demo.slug, "--bootstrap", "20", "--out", str(tmp_path / "app"))
    _run("export_engine_data", seeded_demo.slug, str(tmp_path / "export"))
    export = tmp_path / "export"
    subprocess.run(
        [
            sys.executable, "-m", "modeling.engine", "evaluate",
            "--linguistic", str(export / "linguistic.csv"),
            "--responses", str(export / "responses.csv"),
            "--forms", str(export / "forms.csv"),
            "--bootstrap", "20", "--out", str(tmp_path / "cli"),
        ],
        check=True, cwd=ROOT, capture_output=True,
    )  # fmt: skip
    cli = (tmp_path / "cli" / "evaluation.json").read_bytes()
    assert (tmp_path / "app" / "evaluation.json").read_bytes() == cli
    run = ModelRun.objects.filter(study=seeded_demo, bootstrap=20).get()
    assert run.evaluation_json.encode() == cli
    assert run.protocol == 3
    data = json.loads(cli)
    assert data["options"]["protocol"] == 3
    assert data["referring_forms"]["n"] == len(read_forms(export / "forms.csv"))


@pytest.mark.django_db
def test_the_report_shows_the_form_models_and_the_tree(seeded_demo, researcher):
    from modeling.engine.form_models import FORM_MODELS
    from modeling.engine.report import label

    run = ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED).first()
    forms = run.evaluation.referring_forms
    assert forms is not None and forms.n > 0
    client = Client()
    client.force_login(researcher)
    page = client.get(f"/modeling/{seeded_demo.slug}/runs/{run.pk}/").content.decode()
    assert "Which form should a robot use?" in page
    for model in FORM_MODELS:
        assert f'data-model="{model}"' in page
        assert label(model).replace("(", "").split()[0] in page
    assert "Han &amp; Williams, CogSci 2023" in page
    assert 'id="forms-verdict"' in page and "Here the status-informed models" in page
    figure = client.get(f"/modeling/{seeded_demo.slug}/runs/{run.pk}/figures/form-tree.svg")
    assert figure.status_code == 200 and b"<svg" in figure.content


@pytest.mark.django_db
def test_a_run_without_forms_has_no_form_section(imported_study, researcher):
    from modeling.services.runs import model_run_create

    run = model_run_create(study=imported_study, bootstrap=0)
    assert run.evaluation.referring_forms is None and run.protocol == 2
    client = Client()
    client.force_login(researcher)
    page = client.get(f"/modeling/{imported_study.slug}/runs/{run.pk}/").content.decode()
    assert "Which form should a robot use?" not in page
    figure = client.get(f"/modeling/{imported_study.slug}/runs/{run.pk}/figures/form-tree.svg")
    assert figure.status_code == 404
