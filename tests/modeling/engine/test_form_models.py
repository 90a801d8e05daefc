"""The form models of protocol 3 (steps 25-26): features by hand, folds by naive refits, tests."""

import json
from collections import Counter

import numpy as np
import pandas as pd
import pytest
from scipy.stats import beta
from sklearn.tree import DecisionTreeClassifier
from statsmodels.stats.contingency_tables import mcnemar
from statsmodels.stats.multitest import multipletests

from modeling.engine import simulate_study, write_engine_csvs
from modeling.engine.cli import main
from modeling.engine.evaluation import evaluate, uniform_fold_beliefs
from modeling.engine.form_models import (
    FEATURES,
    FORM_MODELS,
    FormFeatures,
    FormTree,
    HierarchyRule,
    MajorityForm,
    predict_tree,
    state_grids,
)
from modeling.engine.forms import FORMS
from modeling.engine.inputs import FormsTable, parse_forms, parse_inputs
from modeling.engine.io import forms_csv, read_forms, read_linguistic, read_responses
from modeling.engine.report import render_markdown
from modeling.engine.study import study_arrays

SIM = {"n_participants": 120, "n_monologues": 4, "n_utterances": 5, "n_objects": 4}


def _forms_for(linguistic: pd.DataFrame, seed: int = 0) -> pd.DataFrame:
    """Return a forms table: one expression for every mentioned (M or T) cell, forms drawn."""
    rng = np.random.default_rng(seed)
    mentioned = linguistic[linguistic["N"].astype(float) < 0.5]
    choice = rng.choice(["it", "that", "the_N", "a_N", "this_N"], size=len(mentioned))
    return pd.DataFrame(
        {
            "monologue": mentioned["monologue"].to_numpy(),
            "utterance": mentioned["utterance"].to_numpy(),
            "object": mentioned["object"].to_numpy(),
            "form": choice,
        }
    )


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("forms")
    study = simulate_study(seed=3, **SIM)
    linguistic, responses = write_engine_csvs(study.linguistic, study.responses, folder)
    forms = folder / "forms.csv"
    forms.write_text(forms_csv(_forms_for(read_linguistic(linguistic))))
    return linguistic, responses, forms


@pytest.fixture(scope="module")
def evaluated(files):
    linguistic, responses, forms = (
        read_linguistic(files[0]),
        read_responses(files[1]),
        read_forms(files[2]),
    )
    result = evaluate(linguistic, responses, bootstrap=0, forms=forms)
    table, parsed = parse_inputs(linguistic, responses)
    study = study_arrays(table, parsed)
    forms_table, problems = parse_forms(forms, table)
    assert problems == []
    return result, study, forms_table


def _hand_table():
    """Two monologues of three steps, two objects; object 0 mentioned at steps 1 and 3 of m0."""
    return FormsTable(
        monologue=np.array([0, 0, 1]),
        utterance=np.array([1, 3, 2]),
        object=np.array([0, 0, 1]),
        form=np.array([FORMS.index("the_N"), FORMS.index("it"), FORMS.index("a_N")]),
    )


def _hand_grids():
    p_l = np.zeros((2, 3, 2, 3))
    p_l[:, :, :] = (1.0, 0.0, 0.0)  # N everywhere ...
    p_l[0, 0, 0] = (0.2, 0.3, 0.5)  # ... but T for object 0 at step 1 of m0
    p_l[0, 2, 0] = (0.1, 0.6, 0.3)  # and M at step 3
    p_l[1, 1, 1] = (0.0, 1.0, 0.0)
    beliefs = np.zeros((2, 3, 2, 3))
    beliefs[:, :, :] = (0.1, 0.2, 0.7)  # F
    beliefs[0, 0, 0] = (0.6, 0.3, 0.1)  # I after step 1
    beliefs[0, 1, 0] = (0.2, 0.5, 0.3)  # A after step 2
    beliefs[0, 1, 1] = (0.4, 0.4, 0.2)  # a tie I/A after step 2: I, the first
    return state_grids(beliefs, p_l, _hand_table())


def test_features_at_the_first_step_are_the_prior_n_never_mentioned_and_no_active_other():
    features = _hand_grids().features(np.array([0]), np.array([1]), np.array([0]))
    assert features.matrix.tolist() == [[1 / 3, 1 / 3, 1 / 3, 1, 0, 0, 5, 0]]
    # Nothing said yet: the status the hierarchy's rule reads is F.
    assert features.status.tolist() == [2]


def test_features_read_the_state_after_the_previous_step():
    grids = _hand_grids()
    # t = 2 of m0, object 0: belief after step 1, L of step 1 (T), mentioned at step 1.
    row = grids.features(np.array([0]), np.array([2]), np.array([0]))
    assert row.matrix.tolist() == [[0.6, 0.3, 0.1, 0, 0, 1, 1, 0]]
    assert row.status.tolist() == [0]
    # t = 3 of m0, object 0: last mentioned at step 1, two steps ago; object 1 is I (a tie).
    row = grids.features(np.array([0]), np.array([3]), np.array([0]))
    assert row.matrix.tolist() == [[0.2, 0.5, 0.3, 1, 0, 0, 2, 1]]
    assert row.status.tolist() == [1]
    # t = 4 (after the last step) of m0, object 0: mentioned at step 3; object 1 F again.
    row = grids.features(np.array([0]), np.array([4]), np.array([0]))
    assert row.matrix.tolist() == [[0.1, 0.2, 0.7, 0, 1, 0, 1, 0]]
    # Object 1 of m0 is never mentioned: 5 steps since at every t.
    rows = grids.features(np.zeros(4, int), np.arange(1, 5), np.ones(4, int))
    assert rows.matrix[:, 6].tolist() == [5, 5, 5, 5]


def test_steps_since_a_mention_are_capped_at_five():
    p_l = np.zeros((2, 8, 1, 3))
    p_l[..., 0] = 1.0
    beliefs = np.tile((0.1, 0.2, 0.7), (2, 8, 1, 1))
    table = FormsTable(np.array([0, 1]), np.array([1, 1]), np.array([0, 0]), np.array([0, 0]))
    grids = state_grids(beliefs, p_l, table)
    rows = grids.features(np.zeros(8, int), np.arange(2, 10), np.zeros(8, int))
    assert rows.matrix[:, 6].tolist() == [1, 2, 3, 4, 5, 5, 5, 5]


def test_the_hierarchy_rule_maps_i_a_f_to_it_that_the_n():
    features = FormFeatures(np.zeros((3, len(FEATURES))), np.array([0, 1, 2]))
    predicted = HierarchyRule().fit(features, np.array(["a_N"] * 3)).predict(features)
    assert predicted.tolist() == ["it", "that", "the_N"]


def test_the_majority_form_breaks_ties_by_the_order_of_the_forms():
    features = FormFeatures(np.zeros((4, len(FEATURES))), np.zeros(4, int))
    fitted = MajorityForm().fit(features, np.array(["the_N", "that", "that", "the_N"]))
    assert fitted.form_ == "that"  # "that" comes before "the_N" in FORMS
    assert MajorityForm().fit(features, np.array(["a_N", "it", "a_N", "a_N"])).form_ == "a_N"


def _expressions(study, forms_table):
    grids = state_grids(uniform_fold_beliefs(study, alpha=0.0), study.p_l, forms_table)
    order = np.lexsort((forms_table.object, forms_table.utterance, forms_table.monologue))
    m, t, o = (
        forms_table.monologue[order],
        forms_table.utterance[order],
        forms_table.object[order],
    )
    human = np.asarray(FORMS, dtype=object)[forms_table.form[order]]
    return grids, m, t, o, human


def test_leave_one_monologue_out_equals_a_naive_refit_per_fold(evaluated):
    result, study, forms_table = evaluated
    out = result.referring_forms
    grids, m, t, o, human = _expressions(study, forms_table)
    features = grids.features(m, t, o).matrix
    predictions = pd.DataFrame([{"m": p["monologue"], **p["predicted"]} for p in out.predictions])
    choices = pd.DataFrame(
        [
            {"m": c["monologue"], "k": c["prefix"], "o": c["object"], **c["forms"]}
            for c in out.choices
        ]
    )
    assert len(choices) == int(study.lengths.sum()) * len(study.objects)
    for index, name in enumerate(study.monologues):
        keep = m != index
        tree = DecisionTreeClassifier(max_depth=4, min_samples_leaf=2, random_state=0)
        tree.fit(features[keep], human[keep])
        counts = Counter(human[keep])
        majority = max(FORMS, key=lambda f: (counts[f], -FORMS.index(f)))
        held = predictions[predictions["m"] == name]
        assert held["rfs_tree"].tolist() == tree.predict(features[~keep]).tolist()
        assert set(held["rfs_majority"]) <= {majority}
        mine = choices[choices["m"] == name]
        k = mine["k"].to_numpy()
        obj = np.asarray([study.objects.index(x) for x in mine["o"]])
        at = grids.features(np.full(len(k), index), k + 1, obj)
        assert mine["rfs_tree"].tolist() == tree.predict(at.matrix).tolist()
        assert set(mine["rfs_majority"]) == {majority}
        assert mine["rfs_gh"].tolist() == [["it", "that", "the_N"][s] for s in at.status]
    assert set(choices["rfs_indefinite"]) == {"a_N"}
    # The folds differ: a check that a single fit everywhere would fail.
    assert choices["rfs_tree"].nunique() > 1 and predictions["rfs_majority"].nunique() > 1


def test_choices_carry_the_human_form_of_the_next_step(evaluated):
    result, study, forms_table = evaluated
    _grids, m, t, o, human = _expressions(study, forms_table)
    first = {}
    for key, form in zip(zip(m, t, o, strict=True), human, strict=True):
        first.setdefault(key, form)
    for choice in result.referring_forms.choices:
        key = (
            study.monologues.index(choice["monologue"]),
            choice["prefix"] + 1,
            study.objects.index(choice["object"]),
        )
        assert choice["forms"]["human"] == first.get(key)
    assert any(c["forms"]["human"] is None for c in result.referring_forms.choices)
    assert any(c["forms"]["human"] is not None for c in result.referring_forms.choices)


def test_scores_match_scipy_and_statsmodels(evaluated):
    out = evaluated[0].referring_forms
    truth = np.array([p["form"] for p in out.predictions])
    hits = {
        name: np.array([p["predicted"][name] for p in out.predictions]) == truth
        for name in FORM_MODELS
    }
    assert out.n == len(truth)
    for name in FORM_MODELS:
        k, n = int(hits[name].sum()), len(truth)
        # Clopper-Pearson from the beta quantiles, written out.
        low = 0.0 if k == 0 else beta.ppf(0.025, k, n - k + 1)
        high = 1.0 if k == n else beta.ppf(0.975, k + 1, n - k)
        assert out.accuracy[name].ci95 == pytest.approx((low, high), abs=1e-9)
        assert out.confusion[name].sum() == n and np.trace(out.confusion[name]) == k
    pairs = [(a, b) for i, a in enumerate(FORM_MODELS) for b in FORM_MODELS[i + 1 :]]
    assert [(c.a, c.b) for c in out.comparisons] == pairs
    exact = []
    for comparison in out.comparisons:
        a, b = hits[comparison.a], hits[comparison.b]
        table = [[(a & b).sum(), (a & ~b).sum()], [(~a & b).sum(), (~a & ~b).sum()]]
        exact.append(min(mcnemar(table, exact=True).pvalue, 1.0))
        assert comparison.p_exact == pytest.approx(exact[-1], rel=1e-12)
    holm = multipletests(exact, method="holm")[1]
    assert [c.p_exact_holm for c in out.comparisons] == pytest.approx(holm, rel=1e-12)


def test_macro_f1_is_the_mean_f1_over_the_forms_seen():
    from modeling.engine.form_models import form_confusion

    truth = np.array(["it", "it", "the_N", "a_N"], dtype=object)
    predicted = np.array(["it", "the_N", "the_N", "it"], dtype=object)
    confusion = form_confusion(truth, predicted)
    assert confusion[FORMS.index("it"), FORMS.index("the_N")] == 1
    # it: P 1/2 R 1/2 F 1/2; the_N: P 1/2 R 1 F 2/3; a_N: 0 -> mean 7/18.
    from sklearn.metrics import f1_score

    assert f1_score(truth, predicted, average="macro") == pytest.approx(7 / 18)


def test_the_tree_kept_as_json_chooses_what_scikit_learn_chooses(evaluated):
    result, study, forms_table = evaluated
    grids, m, t, o, human = _expressions(study, forms_table)
    features = grids.features(m, t, o)
    tree = FormTree().fit(features, human)
    kept = json.loads(json.dumps(result.referring_forms.tree))
    assert kept == tree.to_dict()
    rng = np.random.default_rng(0)
    probes = np.column_stack(
        [rng.dirichlet(np.ones(3), 200), np.eye(3)[rng.integers(0, 3, 200)], rng.integers(1, 6, 200),
         rng.integers(0, 4, 200)]
    )  # fmt: skip
    expected = tree.tree_.predict(probes).tolist()
    assert [predict_tree(kept, row) for row in probes] == expected
    assert result.referring_forms.tree_rules == tree.rules()
    assert "steps_since_mention" in tree.rules() or "belief" in tree.rules()


def test_forms_change_nothing_else_and_record_protocol_3(files, evaluated, tmp_path):
    linguistic, responses = read_linguistic(files[0]), read_responses(files[1])
    without = evaluate(linguistic, responses, bootstrap=0).to_dict()
    with_forms = evaluated[0].to_dict()
    referring = with_forms.pop("referring_forms")
    assert with_forms["options"].pop("protocol") == 3
    assert without["options"].pop("protocol") == 2
    assert with_forms == without
    assert "referring_forms" not in without
    assert "Which form" not in render_markdown(evaluate(linguistic, responses, bootstrap=0))
    assert set(referring) >= {"n", "accuracy", "macro_f1", "confusion", "comparisons", "choices"}


def test_the_result_reads_back_from_its_json(evaluated):
    from modeling.engine.results import EvaluationResult

    data = json.loads(json.dumps(evaluated[0].to_dict()))
    assert EvaluationResult.from_dict(data).to_dict() == data


def test_forms_csv_round_trips_byte_for_byte(files, tmp_path):
    text = files[2].read_text()
    path = tmp_path / "forms.csv"
    tricky = text + "=m1,1,-o,it\n"
    path.write_text(forms_csv(read_forms_lenient(tricky, tmp_path)))
    assert forms_csv(read_forms(path)) == path.read_text()
    assert forms_csv(read_forms(files[2])) == text


def read_forms_lenient(text, folder):
    source = folder / "raw.csv"
    source.write_text(text)
    return read_forms(source)


def test_the_cli_writes_referring_forms(files, tmp_path, capsys):
    status = main(
        [
            "evaluate",
            *("--linguistic", str(files[0]), "--responses", str(files[1])),
            *("--forms", str(files[2]), "--out", str(tmp_path / "out"), "--bootstrap", "0"),
        ]
    )
    assert status == 0, capsys.readouterr().err
    data = json.loads((tmp_path / "out" / "evaluation.json").read_text())
    assert data["options"]["protocol"] == 3
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## Which form should a speaker use?" in report and "class:" in report
    assert [c["forms"]["rfs_indefinite"] for c in data["referring_forms"]["choices"]] == [
        "a_N"
    ] * len(data["referring_forms"]["choices"])


def _bad_forms(text: str):
    header, first, *rest = text.splitlines()
    monologue, utterance, obj, _ = first.split(",")
    lines = [header, first, *rest]

    def with_line(line):
        return "\n".join([header, line, *rest]) + "\n"

    yield (
        "unknown form",
        with_line(f"{monologue},{utterance},{obj},those"),
        ("F.csv:2: form 'those' is not one of it, this, that"),
    )
    yield (
        "unknown monologue",
        with_line(f"nowhere,{utterance},{obj},it"),
        ("F.csv:2: unknown monologue 'nowhere'"),
    )
    yield (
        "unknown object",
        with_line(f"{monologue},{utterance},ghost,it"),
        ("F.csv:2: unknown object 'ghost'"),
    )
    yield (
        "step out of range",
        with_line(f"{monologue},99,{obj},it"),
        (f"F.csv:2: utterance 99 out of range 1..{SIM['n_utterances']} for monologue"),
    )
    yield (
        "step not a number",
        with_line(f"{monologue},two,{obj},it"),
        ("F.csv:2: utterance 'two' is not a positive integer"),
    )
    yield "empty object", with_line(f"{monologue},{utterance},,it"), "F.csv:2: empty object"
    yield "missing column", text.replace("form", "shape", 1), "F.csv:1: missing column 'form'"
    yield "wrong field count", with_line(f"{first},x"), "F.csv:2: expected 4 fields, found 5"
    only_one = [line for line in lines[1:] if line.split(",")[0] == monologue]
    yield (
        "one monologue",
        "\n".join([header, *only_one]) + "\n",
        ("F.csv:1: the form models need counted expressions in at least two monologues"),
    )


def test_every_bad_forms_csv_exits_2_names_file_and_line_and_writes_nothing(
    files, tmp_path, monkeypatch, capsys
):
    cases = list(_bad_forms(files[2].read_text()))
    assert len(cases) == 9
    for name, text, message in cases:
        folder = tmp_path / name.replace(" ", "_")
        folder.mkdir()
        (folder / "F.csv").write_text(text)
        monkeypatch.chdir(folder)
        status = main(
            [
                "evaluate",
                *("--linguistic", str(files[0]), "--responses", str(files[1])),
                *("--forms", "F.csv", "--out", "out", "--bootstrap", "0"),
            ]
        )
        out, err = capsys.readouterr()
        assert status == 2, (name, err)
        assert message in err, (name, err)
        assert all(line.startswith("F.csv:") for line in err.splitlines()), (name, err)
        assert out == ""
        assert not (folder / "out").exists(), name
