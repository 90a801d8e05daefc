"""The small-sample rule: when a run's accuracies cannot be read beside the paper's, and where."""

from types import SimpleNamespace

import numpy as np
import pytest

from modeling.engine.metrics import accuracy
from modeling.engine.report import render_markdown
from modeling.engine.results import PredictionRow
from modeling.engine.sample import MAX_INTERVAL_WIDTH, cell_sizes, small_sample_warnings


def _evaluation(cells: list[int], hits: dict[str, tuple[int, int]]):
    """Return what the rule reads of an evaluation: 4 monologues x 4 prefixes, cells in order."""
    monologues = {f"m{m}": 4 for m in range(1, 5)}
    predictions = [
        PredictionRow(
            monologue=f"m{k // 4 + 1}",
            object=obj,
            utterance=k % 4 + 1,
            truth="F",
            n_responses=n,
            predicted={},
            beliefs={},
            crowd=[0, 0, n],
            linguistic=[1.0, 0.0, 0.0],
        )
        for k, n in enumerate(cells)
        if n
        for obj in ("a", "b")
    ]
    return SimpleNamespace(
        monologues=monologues,
        predictions=predictions,
        n_participants=sum(cells),
        n_predictions=max(n for _, n in hits.values()),
        accuracy={m: accuracy(np.arange(n) < k) for m, (k, n) in hits.items()},
    )


PAPER_HITS = {"csf_uniform": (105, 128), "fsm": (104, 128), "random": (42, 128)}


def test_the_papers_size_gets_no_warning():
    assert small_sample_warnings(_evaluation([10] * 16, PAPER_HITS), 10) == []


def test_a_cell_count_is_the_most_participants_any_object_of_the_prefix_was_coded_for():
    cells = [10] * 14 + [9, 0]
    assert cell_sizes(_evaluation(cells, PAPER_HITS)) == cells


def test_the_median_cell_below_the_target_warns_and_a_few_short_cells_do_not():
    # Two cells one short, as the paper's 158 of 160: the typical cell still meets the target.
    assert small_sample_warnings(_evaluation([9, 9] + [10] * 14, PAPER_HITS), 10) == []
    half_short = _evaluation([9] * 8 + [10] * 8, PAPER_HITS)
    assert small_sample_warnings(half_short, 10) == [
        "Below the study's target of 10 participants per cell: the median monologue x prefix "
        "cell has 9 participants (152 participants over 16 cells)."
    ]
    assert small_sample_warnings(half_short, 9) == []
    # Without a target (the engine's command line without --target-per-cell) it is not checked.
    assert small_sample_warnings(half_short) == []


def test_an_accuracy_interval_wider_than_20_points_warns_with_the_widths():
    assert MAX_INTERVAL_WIDTH == 0.20
    cells = [10] * 16
    # 52/104 has a 95% Clopper-Pearson interval 19.9 points wide, 50/100 one 20.3 points wide.
    assert small_sample_warnings(_evaluation(cells, {"fsm": (52, 104)})) == []
    assert small_sample_warnings(_evaluation(cells, {"fsm": (50, 100)})) == [
        "Too few predictions to compare with the paper: with 100 predictions the accuracies' "
        "95% Clopper-Pearson intervals are up to 20 points wide (the paper's 128 give at most "
        "17); a difference within them, between the models or from the paper, may be chance."
    ]


def test_the_usability_runs_four_participants_get_both_warnings():
    # 4 participants, 24 predictions, a target of 14 per cell: 16.7 % beside the paper's 82 %.
    cells = [1, 1, 1, 1] + [0] * 12
    warnings = small_sample_warnings(_evaluation(cells, {"csf_uniform": (4, 24)}), 14)
    assert warnings == [
        "Below the study's target of 14 participants per cell: the median monologue x prefix "
        "cell has 0 participants (4 participants over 16 cells).",
        "Too few predictions to compare with the paper: with 24 predictions the accuracies' "
        "95% Clopper-Pearson intervals are up to 33 points wide (the paper's 128 give at most "
        "17); a difference within them, between the models or from the paper, may be chance.",
    ]


@pytest.fixture(scope="module")
def small_evaluation():
    """Evaluate a simulated study of 12 participants over 2 monologues of 3 utterances."""
    from modeling.engine import evaluate, simulate_study

    study = simulate_study(
        n_participants=12, n_monologues=2, n_utterances=3, n_objects=3, n_annotators=1, seed=4
    )
    return evaluate(study.linguistic, study.responses, bootstrap=0)


def test_report_md_says_it_first_in_the_same_words(small_evaluation):
    markdown = render_markdown(small_evaluation, target_per_cell=14)
    lines = [line for line in markdown.splitlines() if line.startswith("> **Small sample.** ")]
    assert [line.removeprefix("> **Small sample.** ") for line in lines] == (
        small_sample_warnings(small_evaluation, 14)
    )
    assert len(lines) == 2
    assert markdown.index("> **Small sample.**") < markdown.index("## Accuracy")


@pytest.fixture
def small_study(db, tmp_path):
    """Import a study of 12 simulated participants whose survey aims for 14 per cell."""
    from modeling.engine.io import read_linguistic, read_responses, write_engine_csvs
    from modeling.engine.simulate import simulate_study
    from modeling.imports import engine_data_import
    from survey.models import SurveySettings

    simulated = simulate_study(
        n_participants=12, n_monologues=2, n_utterances=3, n_objects=3, n_annotators=1, seed=4
    )
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    study, _, _ = engine_data_import(
        slug="small",
        linguistic=read_linguistic(linguistic),
        responses=read_responses(responses),
        create=True,
    )
    SurveySettings.objects.update_or_create(study=study, defaults={"target_per_cell": 14})
    return study


def _banner_items(html: str) -> list[str]:
    import re
    from html import unescape

    banners = re.findall(r"<div class=\"notice small-sample\".*?</div>", html, flags=re.S)
    return [unescape(item) for banner in banners for item in re.findall(r"<li>(.*?)</li>", banner)]


def test_report_page_and_standalone_report_show_the_rule_s_warnings(small_study, rclient):
    from modeling.reports.shown import sample_warnings
    from modeling.services.runs import model_run_create

    run = model_run_create(study=small_study, bootstrap=0)
    expected = sample_warnings(run)
    assert len(expected) == 2 and "target of 14 participants per cell" in expected[0]
    page = rclient.get(run.get_absolute_url()).content.decode()
    assert _banner_items(page) == expected
    assert page.index("small-sample") < page.index('id="accuracy-table"')
    download = rclient.get(f"/modeling/small/runs/{run.pk}/report.html").content.decode()
    assert _banner_items(download) == expected


def test_compare_page_shows_each_small_run_s_warnings(small_study, rclient):
    from modeling.reports.shown import sample_warnings
    from modeling.services.runs import model_run_create

    a = model_run_create(study=small_study, bootstrap=0)
    b = model_run_create(study=small_study, bootstrap=0, alpha=1.0)
    html = rclient.get(f"/modeling/small/compare/?a={a.pk}&b={b.pk}").content.decode()
    assert f"Small sample, run A #{a.pk}:" in html and f"Small sample, run B #{b.pk}:" in html
    assert _banner_items(html) == sample_warnings(a) + sample_warnings(b)


def test_evaluate_study_writes_report_md_against_the_study_s_target(small_study, tmp_path):
    from django.core.management import call_command

    out = tmp_path / "run"
    quiet = open("/dev/null", "w")  # noqa: SIM115
    call_command("evaluate_study", "small", "--bootstrap", "0", "--out", str(out), stdout=quiet)
    markdown = (out / "report.md").read_text()
    assert "> **Small sample.** Below the study's target of 14 participants per cell" in markdown


@pytest.mark.django_db
def test_the_demo_study_of_the_paper_s_size_gets_no_warning(seeded_demo, rclient):
    from modeling.models import ModelRun

    for run in ModelRun.objects.filter(study=seeded_demo, status=ModelRun.Status.FINISHED):
        html = rclient.get(run.get_absolute_url()).content.decode()
        assert "small-sample" not in html, run.pk


def test_the_engine_command_line_warns_against_a_target_it_is_given(tmp_path, capsys):
    from modeling.engine.cli import main
    from modeling.engine.io import write_engine_csvs
    from modeling.engine.simulate import simulate_study

    simulated = simulate_study(
        n_participants=12, n_monologues=2, n_utterances=3, n_objects=3, n_annotators=1, seed=4
    )
    linguistic, responses = write_engine_csvs(simulated.linguistic, simulated.responses, tmp_path)
    files = ["--linguistic", str(linguistic), "--responses", str(responses), "--bootstrap", "0"]
    assert main(["evaluate", *files, "--out", str(tmp_path / "bad"), "--target-per-cell", "0"]) == 2
    assert "--target-per-cell must be at least 1, not 0" in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()
    out = tmp_path / "out"
    assert main(["evaluate", *files, "--out", str(out), "--target-per-cell", "14"]) == 0
    printed = capsys.readouterr().out
    assert "Small sample: Below the study's target of 14 participants per cell" in printed
    assert "> **Small sample.** Below the study's target of 14" in (out / "report.md").read_text()
