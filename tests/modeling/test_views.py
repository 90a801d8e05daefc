"""Researchers' pages: access per role, starting a run, the report and every download."""

import csv
import io
import json
import xml.etree.ElementTree as ET

import pandas as pd
import pytest
from django.urls import reverse
from django.utils.html import escape

from modeling.engine.report import ml_starts_text
from modeling.models import ModelRun
from tests.factories import UserFactory
from tests.modeling.factories import FailedModelRunFactory

# The run form as a researcher submits it: gold statuses, a small bootstrap to stay quick.
RUN_FORM = {
    "alpha": 0,
    "fsm": "W",
    "q1_only": "in_focus",
    "source": "gold",
    "seed": 0,
    "bootstrap": 50,
}


def _urls(run):
    slug, pk = run.study.slug, run.pk
    return [
        reverse("modeling:study", args=[slug]),
        reverse("modeling:report", args=[slug, pk]),
        reverse("modeling:download", args=[slug, pk]),
        reverse("modeling:figure", args=[slug, pk, "accuracy", "svg"]),
        reverse("modeling:table", args=[slug, pk, "accuracy"]),
        reverse("modeling:evaluation", args=[slug, pk]),
        reverse("modeling:model", args=[slug, pk]),
        reverse("modeling:compare", args=[slug]) + f"?a={pk}&b={pk}",
    ]


@pytest.mark.django_db
def test_pages_are_for_researchers_only(client, finished_run, annotator):
    """Anonymous users are sent to log in, annotators refused (403); researchers see the pages."""
    for url in _urls(finished_run):
        response = client.get(url)
        assert response.status_code == 302 and "/accounts/login/" in response["Location"], url
    client.force_login(annotator)
    for url in _urls(finished_run):
        assert client.get(url).status_code == 403, url
    client.force_login(UserFactory())
    assert client.get(_urls(finished_run)[1]).status_code == 403
    client.force_login(finished_run.created_by)
    for url in _urls(finished_run):
        assert client.get(url).status_code == 200, url


@pytest.mark.django_db
def test_run_create_requires_researcher_and_csrf(client, imported_study, annotator, researcher):
    url = reverse("modeling:run_create", args=[imported_study.slug])
    data = RUN_FORM
    client.force_login(annotator)
    assert client.post(url, data).status_code == 403
    assert not ModelRun.objects.exists()
    from django.test import Client

    strict = Client(enforce_csrf_checks=True)
    strict.force_login(researcher)
    assert strict.post(url, data).status_code == 403
    assert not ModelRun.objects.exists()


@pytest.mark.django_db
def test_researcher_starts_a_run_and_sees_the_report(client, imported_study, researcher):
    client.force_login(researcher)
    url = reverse("modeling:run_create", args=[imported_study.slug])
    data = RUN_FORM
    response = client.post(url, data)
    run = ModelRun.objects.get()
    assert response.status_code == 302 and response["Location"] == run.get_absolute_url()
    assert run.created_by == researcher and run.is_finished
    # A second click on the same data and parameters shows the same run.
    assert client.post(url, data)["Location"] == run.get_absolute_url()
    assert ModelRun.objects.count() == 1
    page = client.get(run.get_absolute_url()).content.decode()
    for text in (
        "accuracy-table",
        "U-model",
        "McNemar",
        "csf-table",
        "fsm-table",
        "predictions-table",
        "82.03 (105/128)",
        "48.658",
        "Belief trajectories",
        "Confusion matrices",
        # An imported data set has gold statuses and no annotators to agree.
        "not recorded with this run (it needs two annotators' submissions); Pal et al. 2020: 0.37",
    ):
        assert text in page, text
    assert run.agreement is None


@pytest.mark.django_db
@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("alpha", "-1", "greater than or equal to 0"),
        ("fsm", "X", "Select a valid choice"),
        ("seed", "1.5", "Enter a whole number"),
        ("bootstrap", "999999", "less than or equal to 20000"),
        ("source", "votes", "Select a valid choice"),
    ],
)
def test_run_form_rejects_bad_parameters(client, imported_study, researcher, field, value, message):
    client.force_login(researcher)
    data = {**RUN_FORM, field: value}
    response = client.post(reverse("modeling:run_create", args=[imported_study.slug]), data)
    assert response.status_code == 400
    assert message in response.content.decode()
    assert not ModelRun.objects.exists()


@pytest.mark.django_db
def test_run_on_a_study_without_data_says_why(client, demo_study, researcher):
    client.force_login(researcher)
    data = RUN_FORM
    response = client.post(reverse("modeling:run_create", args=[demo_study.slug]), data)
    assert response.status_code == 400
    assert "no survey responses yet" in response.content.decode()
    assert not ModelRun.objects.exists()


@pytest.mark.django_db
def test_failed_run_shows_its_problems_and_has_no_downloads(client, researcher):
    run = FailedModelRunFactory()
    client.force_login(researcher)
    page = client.get(run.get_absolute_url()).content.decode()
    assert "N + M + T = 0.5, not 1" in page
    assert (
        client.get(reverse("modeling:evaluation", args=[run.study.slug, run.pk])).status_code == 404
    )


@pytest.mark.django_db
def test_unknown_run_figure_and_table_are_404(client, finished_run, researcher):
    client.force_login(researcher)
    slug, pk = finished_run.study.slug, finished_run.pk
    assert client.get(reverse("modeling:report", args=[slug, pk + 100])).status_code == 404
    assert client.get(reverse("modeling:report", args=["other", pk])).status_code == 404
    assert client.get(reverse("modeling:figure", args=[slug, pk, "nope", "svg"])).status_code == 404
    assert client.get(reverse("modeling:table", args=[slug, pk, "nope"])).status_code == 404
    assert client.get(reverse("modeling:model", args=[slug, pk]) + "?prior=x").status_code == 400


@pytest.mark.django_db
def test_figures_download_as_svg_png_pdf(client, finished_run, researcher):
    client.force_login(researcher)
    slug, pk = finished_run.study.slug, finished_run.pk
    names = ["accuracy", "comparisons", "table", "trajectories-m1"]
    for name in names:
        svg = client.get(reverse("modeling:figure", args=[slug, pk, name, "svg"]))
        assert svg["Content-Type"] == "image/svg+xml"
        root = ET.fromstring(svg.content)
        assert root.tag == "{http://www.w3.org/2000/svg}svg"
    png = client.get(reverse("modeling:figure", args=[slug, pk, "table", "png"]) + "?download=1")
    assert png.content.startswith(b"\x89PNG\r\n\x1a\n")
    assert "attachment" in png["Content-Disposition"]
    pdf = client.get(reverse("modeling:figure", args=[slug, pk, "comparisons", "pdf"])).content
    assert pdf.startswith(b"%PDF-") and b"Matplotlib" in pdf


@pytest.mark.django_db
def test_tables_download_as_csv(client, finished_run, researcher):
    from modeling.reports.downloads import CSV_TABLES

    client.force_login(researcher)
    slug, pk = finished_run.study.slug, finished_run.pk
    for name in CSV_TABLES:
        response = client.get(reverse("modeling:table", args=[slug, pk, name]))
        frame = pd.read_csv(io.StringIO(response.content.decode()))
        assert len(frame) > 0, name
    predictions = pd.read_csv(
        io.StringIO(
            client.get(reverse("modeling:table", args=[slug, pk, "predictions"])).content.decode()
        )
    )
    assert len(predictions) == finished_run.n_predictions
    accuracy = list(
        csv.DictReader(
            io.StringIO(
                client.get(reverse("modeling:table", args=[slug, pk, "accuracy"])).content.decode()
            )
        )
    )
    assert accuracy[0]["model"] == "csf_uniform" and accuracy[0]["paper_correct"] == "105"


@pytest.mark.django_db
def test_evaluation_and_model_json(client, finished_run, researcher):
    from modeling.engine.robot import CognitiveStatusEngine

    client.force_login(researcher)
    slug, pk = finished_run.study.slug, finished_run.pk
    body = client.get(reverse("modeling:evaluation", args=[slug, pk])).content.decode()
    assert body == finished_run.evaluation_json
    evaluation = json.loads(body)
    assert evaluation["schema"] == "givenness.evaluation/1"
    model = json.loads(client.get(reverse("modeling:model", args=[slug, pk])).content)
    assert model["table"] == evaluation["table"] and model["prior"] == pytest.approx([1 / 3] * 3)
    engine = CognitiveStatusEngine.from_dict(model, objects=["o1"])
    engine.observe({"o1": "T"})
    assert engine.status("o1") in {"I", "A", "F"}
    informed = json.loads(
        client.get(reverse("modeling:model", args=[slug, pk]) + "?prior=informed").content
    )
    assert informed["prior"] == [0.05, 0.10, 0.85]


@pytest.mark.django_db
def test_standalone_report_is_self_contained(client, finished_run, researcher):
    client.force_login(researcher)
    response = client.get(
        reverse("modeling:download", args=[finished_run.study.slug, finished_run.pk])
    )
    html = response.content.decode()
    assert "attachment" in response["Content-Disposition"]
    assert html.count("<svg") >= 7
    assert "<img" not in html and 'src="/' not in html and 'href="/' not in html
    assert "<style>" in html and "function applyFilters" in html
    assert "accuracy-table" in html


@pytest.mark.django_db
def test_compare_two_runs(client, imported_study, researcher):
    from modeling.services.runs import model_run_create

    a = model_run_create(study=imported_study, alpha=0, bootstrap=0)
    b = model_run_create(study=imported_study, alpha=1, bootstrap=0)
    client.force_login(researcher)
    page = client.get(reverse("modeling:study", args=[imported_study.slug])).content.decode()
    assert "Side by side" in page
    response = client.get(
        reverse("modeling:compare", args=[imported_study.slug]), {"a": a.pk, "b": b.pk}
    )
    text = response.content.decode()
    assert response.status_code == 200 and f"Run A #{a.pk}" in text and f"Run B #{b.pk}" in text
    assert "compare-accuracy" in text
    # Gold statuses of an imported data set: no annotators, so no kappa in either run.
    assert '<th scope="row">annotators&#x27; Fleiss κ</th><td>—</td><td>—</td>' in text
    bad = client.get(
        reverse("modeling:compare", args=[imported_study.slug]), {"a": a.pk, "b": 99999}
    )
    assert bad.status_code == 400


@pytest.mark.django_db
def test_admin_shows_tokens_and_runs_to_researchers(client, finished_run, researcher):
    client.force_login(researcher)
    assert client.get(reverse("admin:authtoken_tokenproxy_changelist")).status_code == 200
    assert client.get(reverse("admin:modeling_modelrun_changelist")).status_code == 200
    change = client.get(reverse("admin:modeling_modelrun_change", args=[finished_run.pk]))
    assert change.status_code == 200


def test_compare_without_a_choice_offers_the_runs(client, researcher, seeded_demo):
    from django.urls import reverse

    client.force_login(researcher)
    response = client.get(reverse("modeling:compare", args=[seeded_demo.slug]))
    assert response.status_code == 200
    assert b'<select name="a"' in response.content
    assert b"Choose two finished runs" in response.content


@pytest.mark.django_db
def test_model_json_downloads_have_distinct_names(client, finished_run, researcher):
    """The uniform- and informed-prior files of one run are named apart; a bad prior is refused."""
    client.force_login(researcher)
    slug, pk = finished_run.study.slug, finished_run.pk
    url = reverse("modeling:model", args=[slug, pk])
    names = {
        prior: client.get(url, {"prior": prior})["Content-Disposition"]
        for prior in ("uniform", "informed")
    }
    assert names["uniform"] == f'attachment; filename="{slug}-run-{pk}-model-uniform-prior.json"'
    assert names["informed"] == f'attachment; filename="{slug}-run-{pk}-model-informed-prior.json"'
    assert client.get(url)["Content-Disposition"] == names["uniform"]
    bad = client.get(url, {"prior": "flat"})
    assert bad.status_code == 400 and "Content-Disposition" not in bad


@pytest.mark.django_db
def test_compare_warns_about_different_data_and_a_run_against_itself(
    client, imported_study, researcher
):
    """Runs on the same data compare silently; different data and a run with itself say so."""
    from modeling.services.runs import model_run_create
    from survey.models import Participant

    a = model_run_create(study=imported_study, alpha=0, bootstrap=0)
    b = model_run_create(study=imported_study, alpha=1, bootstrap=0)
    Participant.objects.filter(study=imported_study).order_by("pk").first().delete()
    c = model_run_create(study=imported_study, alpha=0, bootstrap=0)
    client.force_login(researcher)
    url = reverse("modeling:compare", args=[imported_study.slug])

    same_data = client.get(url, {"a": a.pk, "b": b.pk}).content.decode()
    assert "compare-warning" not in same_data
    different = client.get(url, {"a": a.pk, "b": c.pk}).content.decode()
    n = a.evaluation.to_dict()["n_participants"]
    assert c.evaluation.to_dict()["n_participants"] == n - 1
    assert f"were made on different data ({n} vs {n - 1} participants" in different
    assert different.index("compare-warning") < different.index("compare-accuracy")
    itself = client.get(url, {"a": a.pk, "b": a.pk}).content.decode()
    assert f"Run #{a.pk} is compared with itself" in itself


@pytest.mark.django_db
def test_a_figure_is_drawn_once_then_served_from_the_cache(
    client, finished_run, researcher, monkeypatch
):
    """The second request of a trajectory figure does not redraw it, and gets the same bytes."""
    from modeling import figures

    drawn = []
    real = figures.trajectories_figure
    monkeypatch.setattr(
        figures, "trajectories_figure", lambda *args, **kw: drawn.append(args[1]) or real(*args)
    )
    client.force_login(researcher)
    slug, pk = finished_run.study.slug, finished_run.pk
    url = reverse("modeling:figure", args=[slug, pk, "trajectories-m1", "svg"])
    first, second = client.get(url), client.get(url)
    assert first.status_code == second.status_code == 200
    assert drawn == ["m1"] and first.content == second.content
    # Another format is another drawing, kept apart.
    client.get(reverse("modeling:figure", args=[slug, pk, "trajectories-m1", "png"]))
    assert drawn == ["m1", "m1"]
    # The standalone report inlines the cached SVG instead of drawing it again.
    client.get(reverse("modeling:download", args=[slug, pk]))
    assert drawn.count("m1") == 2


@pytest.mark.django_db
def test_the_download_reads_its_drawn_figures_in_one_query(
    client, finished_run, researcher, django_assert_num_queries
):
    from modeling.reports import figure_files

    figure_files.figures_draw(finished_run)
    client.force_login(researcher)
    url = reverse("modeling:download", args=[finished_run.study.slug, finished_run.pk])
    # Session, user, roles, the user's access to the study, the study, the run, the survey
    # settings (the small-sample rule's target), and every figure from the cache together (one
    # read per figure before: 14).
    with django_assert_num_queries(8):
        response = client.get(url)
    assert response.status_code == 200 and response.content.count(b"<svg") >= 7


@pytest.mark.django_db
def test_report_reserves_the_trajectory_figures_room(client, finished_run, researcher):
    """Each trajectory image has the size its SVG has, so the page does not jump as it loads."""
    from modeling import figures

    client.force_login(researcher)
    slug, pk = finished_run.study.slug, finished_run.pk
    page = client.get(reverse("modeling:report", args=[slug, pk])).content.decode()
    svg = client.get(reverse("modeling:figure", args=[slug, pk, "trajectories-m1", "svg"]))
    root = ET.fromstring(svg.content)
    width_pt, height_pt = (float(root.get(k).removesuffix("pt")) for k in ("width", "height"))
    # An SVG's points are 4/3 CSS px.
    width, height = round(width_pt * 4 / 3), round(height_pt * 4 / 3)
    assert figures.fixed_size(finished_run.evaluation, "trajectories-m1") == (width, height)
    assert f'width="{width}" height="{height}"' in page
    assert "Drawing the figure…" in page


def test_the_report_says_how_csf_ml_was_started(client, finished_run, researcher):
    client.force_login(researcher)
    starts = finished_run.evaluation.ml_starts
    assert starts is not None and starts["full_starts"] == 4
    page = client.get(reverse("modeling:report", args=[finished_run.study.slug, finished_run.pk]))
    html = page.content.decode()
    assert 'id="ml-starts"' in html and escape(ml_starts_text(starts)) in html
