"""csf_ml (docs/design.md protocol 2, steps 13-19): gradients, recovery, likelihood, naive agreement."""

import numpy as np
import pytest
from scipy.optimize import check_grad, minimize
from scipy.stats import chi2
from sklearn.exceptions import NotFittedError

from modeling.engine import leave_one_out, ml, simulate_study
from modeling.engine.counts import transition_counts
from modeling.engine.evaluation import MODELS, evaluate
from modeling.engine.filter import INFORMED_PRIOR, UNIFORM_PRIOR, filter_beliefs, table_from_counts
from modeling.engine.inputs import parse_inputs
from modeling.engine.leave_one_out import leave_one_out_fits
from modeling.engine.ml import MaximumLikelihoodFilter, log_likelihood
from modeling.engine.multimodal import joint_observations
from modeling.engine.reference import ml_folds_naive, ml_log_likelihood_naive
from modeling.engine.simulate import MEMORY_TABLE
from modeling.engine.study import study_arrays


def arrays(study):
    """Return (histograms, p_l, lengths) of a simulated study."""
    parsed = study_arrays(*parse_inputs(study.linguistic, study.responses))
    return parsed.histograms.astype(float), parsed.p_l, parsed.lengths


def random_data(seed, n_monologues=3, t_max=4, n_objects=3):
    """Return random histograms and p_l with uneven lengths, empty cells and soft statuses."""
    rng = np.random.default_rng(seed)
    p_l = rng.dirichlet([0.5, 0.5, 0.5], size=(n_monologues, t_max, n_objects))
    histograms = rng.integers(0, 6, size=(n_monologues, t_max, n_objects, 3)).astype(float)
    histograms[rng.random(histograms.shape[:3]) < 0.3] = 0
    lengths = rng.integers(1, t_max + 1, size=n_monologues)
    return histograms, p_l, lengths


@pytest.mark.parametrize("beta", [0.0, 0.7])
@pytest.mark.parametrize("seed", range(4))
def test_analytic_gradient_matches_finite_differences(seed, beta):
    histograms, p_l, lengths = random_data(seed)
    data = ml._sequences(histograms, p_l, lengths)
    rows = ml._active_rows(data.p_l)
    rng = np.random.default_rng(seed + 100)
    theta = rng.normal(scale=0.8, size=3 * int(rows.sum()) + 3)

    def value(x):
        return float(ml._objective(x[None], rows, data, None, beta)[0][0])

    def grad(x):
        return ml._objective(x[None], rows, data, None, beta)[1][0]

    scale = np.linalg.norm(grad(theta)) + 1.0
    assert check_grad(value, grad, theta, epsilon=1e-6) < 1e-5 * scale
    # The per-sequence terms, the weighted batch and the total agree with each other.
    ll_seq, grad_seq = ml._per_sequence(theta, rows, data)
    total, total_grad = ml._objective(theta[None], rows, data, None, 0.0)
    assert ll_seq.sum() == pytest.approx(total[0], rel=1e-12)
    np.testing.assert_allclose(grad_seq.sum(axis=0), total_grad[0], rtol=1e-10, atol=1e-10)
    weights = rng.random((2, data.n_sequences))
    batch, batch_grad = ml._objective(np.stack([theta, theta]), rows, data, weights, 0.0)
    np.testing.assert_allclose(batch, weights @ ll_seq, rtol=1e-12)
    np.testing.assert_allclose(batch_grad, weights @ grad_seq, rtol=1e-10, atol=1e-10)


def test_log_likelihood_equals_the_naive_sum():
    histograms, p_l, lengths = random_data(7, n_monologues=2, t_max=3, n_objects=2)
    table = np.random.default_rng(1).dirichlet([1, 1, 1], size=(3, 3))
    prior = np.array([0.2, 0.3, 0.5])
    sequences = []
    for m in range(2):
        for o in range(2):
            steps = [
                (p_l[m, t, o].tolist(), histograms[m, t, o].tolist()) for t in range(lengths[m])
            ]
            sequences.append(steps)
    expected = ml_log_likelihood_naive(table.tolist(), prior.tolist(), sequences)
    assert log_likelihood(table, prior, histograms, p_l, lengths) == pytest.approx(expected)


def test_log_likelihood_of_an_impossible_report_is_minus_infinity():
    histograms = np.zeros((1, 1, 1, 3))
    histograms[0, 0, 0, 0] = 2  # two reports of I ...
    p_l = np.array([[[[1.0, 0.0, 0.0]]]])
    table = np.zeros((3, 3, 3))
    table[:, :, 2] = 1  # ... under a table that only ever says F
    assert log_likelihood(table, UNIFORM_PRIOR, histograms, p_l) == -np.inf


@pytest.mark.parametrize("seed", range(8))
def test_recovers_the_generating_table_and_prior_where_the_papers_estimator_does_not(seed):
    """16 monologues x 6 utterances x 6 objects, 20,000 participants, no crowd noise.

    How close the fit must come follows from the sample size through the likelihood: twice the
    log-likelihood ratio of the fit over the generating parameters is asymptotically chi-squared
    with one degree of freedom per free parameter (two per row with data, two for the prior), so
    it stays below that distribution's 0.9999 quantile. A fixed tolerance on the prior does not
    follow the sample: its standard error here is 0.02-0.07, and on some seeds the fit's prior
    lies on the simplex's boundary. The paper's estimator (step 5) pairs answers of different
    participants and is off by more than 0.2, at least twice the fit's error.
    """
    study = simulate_study(
        n_monologues=16,
        n_utterances=6,
        n_objects=6,
        n_participants=20_000,
        table=MEMORY_TABLE,
        noise=0.0,
        attention_fail_rate=0.0,
        seed=seed,
    )
    histograms, p_l, lengths = arrays(study)
    # Where a cell's in-focus mass would exceed 1 (Q1 names one object) the simulator scales it
    # down, and there the crowd does not report the filter's belief; with this table that happens
    # in a few cells at most (3 of 96 on one seed).
    focus = study.cell_probabilities[..., 0].sum(axis=2)
    assert np.mean(focus >= 1 - 1e-9) < 0.05
    fit = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    assert fit.converged_
    truth = log_likelihood(MEMORY_TABLE, study.prior, histograms, p_l, lengths)
    free_parameters = 2 * int(fit.active_rows_.sum()) + 2
    assert 0 <= 2 * (fit.log_likelihood_ - truth) < chi2.ppf(0.9999, free_parameters)
    paper = table_from_counts(transition_counts(histograms, p_l))
    ml_error = np.abs(fit.table_ - MEMORY_TABLE).max()
    paper_error = np.abs(paper - MEMORY_TABLE).max()
    assert paper_error > 0.2 and paper_error > 2 * ml_error


@pytest.mark.parametrize("seed", range(3))
def test_log_likelihood_is_never_below_the_papers_table(seed):
    study = simulate_study(seed=seed, n_participants=300)
    histograms, p_l, lengths = arrays(study)
    fit = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    paper = table_from_counts(transition_counts(histograms, p_l), 0.5)
    assert fit.log_likelihood_ == pytest.approx(
        log_likelihood(fit.table_, fit.prior_, histograms, p_l)
    )
    for prior in (UNIFORM_PRIOR, INFORMED_PRIOR):
        assert fit.log_likelihood_ >= log_likelihood(paper, prior, histograms, p_l, lengths)

    # ... nor below the paper's table with the prior that suits that table best.
    def negative(logits):
        prior = np.exp(np.append(logits, 0.0))
        return -log_likelihood(paper, prior / prior.sum(), histograms, p_l, lengths)

    best = minimize(negative, np.zeros(2), method="Nelder-Mead", options={"xatol": 1e-8})
    assert fit.log_likelihood_ >= -best.fun


@pytest.mark.parametrize("cues", [False, True])
@pytest.mark.parametrize("seed", range(3))
def test_fold_objective_on_the_prefix_tree_equals_the_weighted_pass_over_every_sequence(seed, cues):
    """Shared prefixes, a step without linguistic data, empty cells, a node without children."""
    histograms, p_l, lengths = random_data(seed, n_monologues=4, t_max=4, n_objects=3)
    p_l[1:, :2] = p_l[0, :2]  # monologues that start alike share their first prefixes
    p_l[2, 1, 1] = 0  # all-zero p_l before a counted step: the identity
    histograms[2, 2, 1] = 1
    lengths[2] = 4
    histograms[3, 2, 0], histograms[3, 3, 0] = (1, 0, 2), 0  # a node that ends its sequence
    histograms[2, 3, 2], lengths[3] = (2, 1, 0), 4
    if cues:  # the nine symbols (L, C) of protocol 3: 27 rows
        p_c = np.random.default_rng(seed + 10).dirichlet(np.ones(3), size=p_l.shape[:3])
        p_l = joint_observations(p_l, p_c)
    data = ml._sequences(histograms, p_l, lengths)
    rows = ml._active_rows(data.p_l)
    prefixes = leave_one_out._prefixes(data, 4, 3)
    assert prefixes.n_nodes < data.counts.shape[0] * data.counts.shape[1]
    assert any(padding.max() == 1 for padding in prefixes.padding)
    childless = [
        len(np.setdiff1d(np.arange(len(prefixes.parent[t - 1])), prefixes.parent[t]))
        for t in range(1, len(prefixes.parent))
    ]
    assert any(childless)
    folds = np.arange(12)
    monologue, obj = folds // 3, folds % 3
    sequence = np.arange(12)
    weights = (
        (monologue[:, None] != sequence[None] // 3) & (obj[:, None] != sequence[None] % 3)
    ).astype(float)
    theta = np.random.default_rng(seed).normal(size=(12, 3 * int(rows.sum()) + 3))
    expected = ml._objective(theta, rows, data, weights, 0.4)
    got = leave_one_out._fold_objective(
        theta, rows, prefixes, prefixes.fold_counts(monologue, obj), 0.4
    )
    np.testing.assert_allclose(got[0], expected[0], rtol=1e-12)
    np.testing.assert_allclose(got[1], expected[1], rtol=1e-9, atol=1e-9)


def test_rows_whose_linguistic_status_never_occurs_stay_uniform():
    histograms, p_l, lengths = random_data(3, n_monologues=3, t_max=3, n_objects=3)
    p_l[..., 2] = 0  # no topic anywhere
    p_l /= p_l.sum(axis=-1, keepdims=True)
    fit = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    np.testing.assert_array_equal(fit.table_[:, 2], np.full((3, 3), 1 / 3))
    assert fit.active_rows_[:, :2].all() and not fit.active_rows_[:, 2].any()
    folds = leave_one_out_fits(histograms, p_l, lengths, full=fit)
    np.testing.assert_array_equal(folds.tables[..., 2, :], np.full((3, 3, 3, 3), 1 / 3))


def test_smoothing_keeps_the_fit_inside_the_simplex():
    histograms, p_l, lengths = random_data(5)
    plain = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    smooth = MaximumLikelihoodFilter(ml_alpha=2.0).fit(histograms, p_l, lengths)
    assert smooth.table_[smooth.active_rows_].min() > plain.table_[plain.active_rows_].min()
    assert smooth.log_likelihood_ <= plain.log_likelihood_ + 1e-9
    assert smooth.objective_ < smooth.log_likelihood_
    with pytest.raises(ValueError, match="ml_alpha"):
        MaximumLikelihoodFilter(ml_alpha=-1).fit(histograms, p_l, lengths)


def test_estimator_contract():
    histograms, p_l, lengths = random_data(2)
    estimator = MaximumLikelihoodFilter(ml_alpha=0.5)
    assert estimator.fit(histograms, p_l, lengths) is estimator
    assert estimator.table_.shape == (3, 3, 3) and estimator.prior_.shape == (3,)
    np.testing.assert_allclose(estimator.table_.sum(axis=-1), 1)
    beliefs = estimator.predict_proba("NMTN")
    expected = filter_beliefs(estimator.table_, np.eye(3)[[0, 1, 2, 0]][None], estimator.prior_)
    np.testing.assert_allclose(beliefs, expected[0])
    assert list(estimator.predict("NMTN")) == ["IAF"[k] for k in beliefs.argmax(axis=1)]
    warm = MaximumLikelihoodFilter(ml_alpha=0.5).fit(histograms, p_l, lengths, start=estimator)
    assert warm.objective_ == pytest.approx(estimator.objective_, rel=1e-8)
    with pytest.raises(NotFittedError, match="not fitted"):
        MaximumLikelihoodFilter().predict_proba("N")


def _agree(fast_table, fast_prior, naive_table, naive_prior, sequences):
    """Assert step 17's agreement: predictions match wherever the top two beliefs differ."""
    fast = filter_beliefs(fast_table, sequences, fast_prior)
    naive = filter_beliefs(np.asarray(naive_table), sequences, np.asarray(naive_prior))
    ordered = np.sort(naive, axis=-1)
    clear = ordered[..., 2] - ordered[..., 1] > 1e-6
    assert (fast.argmax(-1) == naive.argmax(-1))[clear].all()


@pytest.mark.parametrize("seed", [0, 1])
def test_folds_agree_with_a_naive_cold_started_refit_of_every_fold(seed):
    """Agreement of step 17 between warm-started folds and naive cold-started refits.

    The data must determine the fit: with a handful of sequences per fold (say 3 x 3 objects
    and monologues) the likelihood has several optima, and a warm and a cold start may end in
    different ones, both meeting the stopping rule. 6 x 6 sequences of 4 utterances, 3,000
    participants and the noise-free MEMORY_TABLE crowd determine it; the naive refit is slow,
    so three folds are checked.
    """
    study = simulate_study(
        seed=seed,
        n_monologues=6,
        n_utterances=4,
        n_objects=6,
        n_participants=3000,
        table=MEMORY_TABLE,
        noise=0.0,
        attention_fail_rate=0.0,
    )
    histograms, p_l, lengths = arrays(study)
    monologues = sorted(study.linguistic["monologue"].unique())
    objects = sorted(study.linguistic["object"].unique())
    keys = [(0, 0), (2, 3), (5, 1)]
    naive = ml_folds_naive(
        study.linguistic, study.responses, folds=[(monologues[i], objects[j]) for i, j in keys]
    )
    full = MaximumLikelihoodFilter().fit(histograms, p_l, lengths)
    assert full.objective_ == pytest.approx(naive[None][2], rel=1e-6)
    folds = leave_one_out_fits(histograms, p_l, lengths, full=full)
    for i, j in keys:
        table, prior, objective = naive[(monologues[i], objects[j])]
        assert folds.objective[i, j] == pytest.approx(objective, rel=1e-6)
        _agree(folds.tables[i, j], folds.priors[i, j], table, prior, p_l[i, :, j][None])


def test_evaluation_carries_csf_ml():
    study = simulate_study(seed=4, n_monologues=3, n_utterances=3, n_objects=4, n_participants=200)
    result = evaluate(study.linguistic, study.responses, bootstrap=0, ml_alpha=0.25).to_dict()
    assert result["models"] == list(MODELS) and MODELS[-2:] == ("always_f", "csf_ml")
    assert result["options"]["protocol"] == 2 and result["options"]["ml_alpha"] == 0.25
    assert np.asarray(result["table_ml"]).shape == (9, 3)
    assert sum(result["prior_ml"]) == pytest.approx(1)
    assert set(result["log_likelihood"]) == {"csf_uniform", "csf_informed", "csf_ml"}
    assert len(result["comparisons"]) == 15  # every pair of the six models, Holm over all
    histograms, p_l, lengths = arrays(study)
    full = MaximumLikelihoodFilter(0.25).fit(histograms, p_l, lengths)
    np.testing.assert_allclose(result["table_ml"], full.table_.reshape(9, 3), atol=1e-6)
    folds = leave_one_out_fits(histograms, p_l, lengths, ml_alpha=0.25, full=full)
    n_objects = p_l.shape[2]
    for record in result["predictions"][:12]:
        m = int(record["monologue"][1:]) - 1
        o = int(record["object"][1:]) - 1
        sequence = p_l[m, :, o][None]
        belief = filter_beliefs(folds.tables[m, o], sequence, folds.priors[m, o])[0]
        assert record["beliefs"]["csf_ml"] == pytest.approx(
            belief[record["utterance"] - 1].tolist()
        )
    assert n_objects == 4


def test_progress_is_reported():
    study = simulate_study(seed=5, n_monologues=2, n_utterances=3, n_objects=3, n_participants=90)
    calls = []
    evaluate(study.linguistic, study.responses, bootstrap=10, progress=lambda *a: calls.append(a))
    assert calls[-1] == (10, 10, "bootstrap replicates")
    folds = [c for c in calls if c[2] == "csf_ml folds"]
    assert folds and folds[-1][:2] == (6, 6)
