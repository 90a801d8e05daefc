"""The form-selection data and the four form models of protocol 3 (steps 25 and 26)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from sklearn.base import BaseEstimator, clone
from sklearn.metrics import f1_score
from sklearn.tree import DecisionTreeClassifier, export_text

from .comparison import Comparison, compare_all
from .filter import UNIFORM_PRIOR
from .forms import FORMS
from .inputs import FormsTable, InputError
from .metrics import Accuracy, accuracy
from .statuses import COGNITIVE_STATUSES, argmax_first

FORM_MODELS = ("rfs_tree", "rfs_gh", "rfs_majority", "rfs_indefinite")
FEATURES = (
    "belief_I",
    "belief_A",
    "belief_F",
    "L_N",
    "L_M",
    "L_T",
    "steps_since_mention",
    "others_I_or_A",
)
MAX_STEPS_SINCE = 5
FAMILIAR = COGNITIVE_STATUSES.index("F")
# The Givenness Hierarchy's form for each predicted status (I, A, F).
HIERARCHY_FORMS = ("it", "that", "the_N")
TREE_SCHEMA = "givenness.form_tree/1"


@dataclass(frozen=True)
class FormFeatures:
    """Step 25's features of n (monologue, step, object) triples.

    ``matrix`` is (n, 8) in the order of FEATURES; ``status`` (n,) the index in (I, A, F) of
    the object's predicted status at t - 1, which the hierarchy's rule reads.
    """

    matrix: np.ndarray
    status: np.ndarray

    def __len__(self) -> int:
        return len(self.status)

    def take(self, index: np.ndarray) -> FormFeatures:
        """Return the features of the rows at index."""
        return FormFeatures(self.matrix[index], self.status[index])


@dataclass(frozen=True)
class StateGrids:
    """The state after each step k = 0..T of every (monologue, object), from which t = k + 1 reads.

    Each grid is indexed [monologue, k, object]; ``belief`` has a last axis of 3.
    """

    belief: np.ndarray
    linguistic: np.ndarray
    steps_since: np.ndarray
    status: np.ndarray
    others_active: np.ndarray

    def features(self, monologue: np.ndarray, t: np.ndarray, obj: np.ndarray) -> FormFeatures:
        """Return the features of the triples (monologue, t, object), t in 1..T_m + 1."""
        k = np.asarray(t, dtype=np.int64) - 1
        matrix = np.column_stack(
            [
                self.belief[monologue, k, obj],
                np.eye(3)[self.linguistic[monologue, k, obj]],
                self.steps_since[monologue, k, obj],
                self.others_active[monologue, k, obj],
            ]
        ).astype(float)
        return FormFeatures(matrix.reshape(-1, len(FEATURES)), self.status[monologue, k, obj])


def state_grids(beliefs: np.ndarray, p_l: np.ndarray, forms: FormsTable) -> StateGrids:
    """Build the states step 25 reads from.

    Parameters
    ----------
    beliefs : ndarray (M, T, O, 3)
        csf_uniform's leave-one-out belief after each step (index t - 1).
    p_l : ndarray (M, T, O, 3)
        The linguistic statuses, zero-padded beyond each monologue's T_m.
    forms : FormsTable
        The counted expressions; an object is mentioned at a step where it has one.

    Notes
    -----
    Before the first step (k = 0) the belief is the uniform prior, L is N, no object has been
    mentioned, and every predicted status is F: nothing has been said yet, so the hierarchy's
    rule starts from "familiar at most" (the FSM's prior) rather than from the first of three
    equal beliefs.
    """
    n_monologues, t_max, n_objects, _ = p_l.shape
    shape = (n_monologues, t_max + 1, n_objects)
    belief = np.empty((*shape, 3))
    belief[:, 0] = UNIFORM_PRIOR
    belief[:, 1:] = beliefs
    linguistic = np.zeros(shape, dtype=np.int64)
    linguistic[:, 1:] = argmax_first(p_l)
    status = np.full(shape, FAMILIAR, dtype=np.int64)
    status[:, 1:] = argmax_first(beliefs)
    active = status != FAMILIAR
    others_active = active.sum(axis=2, keepdims=True) - active
    mentioned = np.zeros(shape, dtype=bool)
    mentioned[forms.monologue, forms.utterance, forms.object] = True
    steps_since = np.full(shape, MAX_STEPS_SINCE, dtype=np.int64)
    for k in range(1, t_max + 1):
        steps_since[:, k] = np.where(
            mentioned[:, k], 1, np.minimum(steps_since[:, k - 1] + 1, MAX_STEPS_SINCE)
        )
    return StateGrids(belief, linguistic, steps_since, status, others_active)


class FormTree(BaseEstimator):
    """``rfs_tree``: a decision tree on step 25's features (scikit-learn's, as step 26 fixes it).

    Attributes
    ----------
    tree_ : DecisionTreeClassifier
    classes_ : ndarray of str
        The forms seen in training, in scikit-learn's (sorted) order.
    """

    def __init__(self, max_depth: int = 4, min_samples_leaf: int = 2, random_state: int = 0):
        self.max_depth = max_depth
        self.min_samples_leaf = min_samples_leaf
        self.random_state = random_state

    def fit(self, features: FormFeatures, forms: np.ndarray) -> FormTree:
        """Fit the tree to the forms of the rows of features."""
        self.tree_ = DecisionTreeClassifier(
            max_depth=self.max_depth,
            min_samples_leaf=self.min_samples_leaf,
            random_state=self.random_state,
        ).fit(features.matrix, np.asarray(forms, dtype=object))
        self.classes_ = self.tree_.classes_
        return self

    def predict(self, features: FormFeatures) -> np.ndarray:
        """Return the form the tree chooses for each row."""
        if len(features) == 0:
            return np.empty(0, dtype=object)
        return np.asarray(self.tree_.predict(features.matrix), dtype=object)

    def rules(self) -> str:
        """Return the fitted tree as indented text rules."""
        return export_text(self.tree_, feature_names=list(FEATURES), decimals=3)

    def to_dict(self) -> dict:
        """Return the fitted tree as a JSON-safe dict that predict_tree walks."""
        tree = self.tree_.tree_
        leaf_class = np.argmax(tree.value[:, 0, :], axis=1)
        return {
            "schema": TREE_SCHEMA,
            "features": list(FEATURES),
            "left": tree.children_left.tolist(),
            "right": tree.children_right.tolist(),
            "feature": tree.feature.tolist(),
            "threshold": tree.threshold.tolist(),
            "samples": tree.n_node_samples.tolist(),
            "form": [str(self.classes_[c]) for c in leaf_class],
        }


def predict_tree(tree: dict, row: np.ndarray) -> str:
    """Return the form a tree of FormTree.to_dict chooses for one row of features."""
    if tree.get("schema") != TREE_SCHEMA:
        raise ValueError(f"expected schema {TREE_SCHEMA!r}, got {tree.get('schema')!r}")
    node = 0
    while tree["left"][node] != -1:
        go_left = row[tree["feature"][node]] <= tree["threshold"][node]
        node = tree["left"][node] if go_left else tree["right"][node]
    return tree["form"][node]


def form_choices(
    tree: dict,
    beliefs: dict[str, np.ndarray],
    linguistic: dict[str, np.ndarray],
    steps_since: dict[str, int],
) -> tuple[dict[str, str], dict[str, int]]:
    """Return the form the tree chooses for each tracked object right after an utterance.

    The features are step 25's at the next step: ``beliefs`` after the utterance,
    ``linguistic`` its p_L per object (N where absent), ``steps_since`` the steps since each
    object was last mentioned before it (5 where absent or more). An object is mentioned when
    its linguistic status is M or T. Returns the forms and the steps since mention to send
    with the next utterance.
    """
    names = list(beliefs)
    if not names:
        return {}, {}
    belief = np.stack([beliefs[o] for o in names])
    status = argmax_first(belief)
    p_l = np.stack([linguistic.get(o, np.eye(3)[0]) for o in names])
    heard = argmax_first(p_l)
    before = np.array(
        [min(int(steps_since.get(o, MAX_STEPS_SINCE)), MAX_STEPS_SINCE) for o in names]
    )
    since = np.where(heard != 0, 1, np.minimum(before + 1, MAX_STEPS_SINCE))
    active = status != FAMILIAR
    others = active.sum() - active
    matrix = np.column_stack([belief, np.eye(3)[heard], since, others]).astype(float)
    forms = {o: predict_tree(tree, row) for o, row in zip(names, matrix, strict=True)}
    return forms, dict(zip(names, since.tolist(), strict=True))


class HierarchyRule(BaseEstimator):
    """``rfs_gh``: the hierarchy's form for the predicted status, I -> it, A -> that, F -> the_N."""

    def fit(self, features: FormFeatures, forms: np.ndarray) -> HierarchyRule:
        """Learn nothing: the rule is fixed."""
        self.classes_ = np.asarray(HIERARCHY_FORMS, dtype=object)
        return self

    def predict(self, features: FormFeatures) -> np.ndarray:
        """Return the hierarchy's form for each row's predicted status."""
        return np.asarray(HIERARCHY_FORMS, dtype=object)[features.status]


class MajorityForm(BaseEstimator):
    """``rfs_majority``: the most common training form, ties by the order of FORMS."""

    def fit(self, features: FormFeatures, forms: np.ndarray) -> MajorityForm:
        """Count the training forms."""
        self.counts_ = form_counts(forms)
        self.form_ = FORMS[int(np.argmax(self.counts_))]
        return self

    def predict(self, features: FormFeatures) -> np.ndarray:
        """Return the majority form for every row."""
        return np.full(len(features), self.form_, dtype=object)


class IndefiniteForm(BaseEstimator):
    """``rfs_indefinite``: always an indefinite noun phrase (a_N)."""

    def fit(self, features: FormFeatures, forms: np.ndarray) -> IndefiniteForm:
        """Learn nothing."""
        self.form_ = "a_N"
        return self

    def predict(self, features: FormFeatures) -> np.ndarray:
        """Return a_N for every row."""
        return np.full(len(features), "a_N", dtype=object)


ESTIMATORS: dict[str, Callable[[], BaseEstimator]] = {
    "rfs_tree": FormTree,
    "rfs_gh": HierarchyRule,
    "rfs_majority": MajorityForm,
    "rfs_indefinite": IndefiniteForm,
}


def form_counts(forms: np.ndarray) -> np.ndarray:
    """Return how often each form of FORMS occurs in forms (names)."""
    index = {form: k for k, form in enumerate(FORMS)}
    codes = np.fromiter((index[f] for f in forms), dtype=np.int64, count=len(forms))
    return np.bincount(codes, minlength=len(FORMS))


def leave_one_monologue_out(
    estimator: BaseEstimator,
    features: FormFeatures,
    forms: np.ndarray,
    groups: np.ndarray,
    targets: FormFeatures,
    target_groups: np.ndarray,
) -> np.ndarray:
    """Return each target row's form from a clone of estimator fitted without its monologue.

    ``groups`` and ``target_groups`` are the monologue of each training and target row.
    """
    out = np.empty(len(targets), dtype=object)
    for group in np.unique(target_groups):
        train = groups != group
        if not train.any():
            raise ValueError(f"no training rows outside monologue {group!r}")
        fitted = clone(estimator).fit(features.take(train), forms[train])
        rows = np.flatnonzero(target_groups == group)
        out[rows] = fitted.predict(targets.take(rows))
    return out


@dataclass(frozen=True)
class ReferringForms:
    """Step 26's result, evaluation.json's ``referring_forms``."""

    n: int
    accuracy: dict[str, Accuracy]
    macro_f1: dict[str, float]
    confusion: dict[str, np.ndarray]
    comparisons: tuple[Comparison, ...]
    tree_rules: str
    tree: dict
    predictions: tuple[dict, ...]
    choices: tuple[dict, ...]

    def to_dict(self) -> dict:
        """Return evaluation.json's referring_forms."""
        return {
            "models": list(FORM_MODELS),
            "forms": list(FORMS),
            "features": list(FEATURES),
            "n": self.n,
            "accuracy": {m: a.to_dict() for m, a in self.accuracy.items()},
            "macro_f1": dict(self.macro_f1),
            "confusion": {
                "rows": "human",
                "columns": "predicted",
                "order": list(FORMS),
                "matrices": {m: c.tolist() for m, c in self.confusion.items()},
            },
            "comparisons": [c.to_dict() for c in self.comparisons],
            "tree_rules": self.tree_rules,
            "tree": self.tree,
            "predictions": list(self.predictions),
            "choices": list(self.choices),
        }

    @classmethod
    def from_dict(cls, data: dict) -> ReferringForms:
        """Return the result read from evaluation.json's referring_forms."""
        return cls(
            n=data["n"],
            accuracy={m: Accuracy.from_dict(a) for m, a in data["accuracy"].items()},
            macro_f1=dict(data["macro_f1"]),
            confusion={
                m: np.asarray(c, dtype=np.int64) for m, c in data["confusion"]["matrices"].items()
            },
            comparisons=tuple(Comparison.from_dict(c) for c in data["comparisons"]),
            tree_rules=data["tree_rules"],
            tree=data["tree"],
            predictions=tuple(data["predictions"]),
            choices=tuple(data["choices"]),
        )


def form_confusion(truth: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """Return the (8, 8) counts over FORMS, rows the human form and columns the predicted one."""
    index = {form: k for k, form in enumerate(FORMS)}
    rows = np.fromiter((index[f] for f in truth), dtype=np.int64, count=len(truth))
    columns = np.fromiter((index[f] for f in predicted), dtype=np.int64, count=len(predicted))
    size = len(FORMS)
    return np.bincount(rows * size + columns, minlength=size * size).reshape(size, size)


def referring_forms(
    *,
    monologues: tuple[str, ...],
    objects: tuple[str, ...],
    lengths: np.ndarray,
    p_l: np.ndarray,
    beliefs: np.ndarray,
    forms: FormsTable,
    source: str = "forms.csv",
) -> ReferringForms:
    """Run step 26's four form models leave-one-monologue-out on a study's counted expressions.

    ``beliefs`` is csf_uniform's leave-one-out belief after each step, (M, T, O, 3).

    Raises
    ------
    InputError
        If the counted expressions come from fewer than two monologues, which leaves a fold
        with nothing to train on.
    """
    if len(np.unique(forms.monologue)) < 2:
        raise InputError(
            [
                f"{source}:1: the form models need counted expressions in at least two "
                "monologues (they are trained leaving one monologue out)"
            ]
        )
    # Protocol order: monologue, step, object; expressions of one key keep their file order.
    order = np.lexsort((forms.object, forms.utterance, forms.monologue))
    m, t, o = forms.monologue[order], forms.utterance[order], forms.object[order]
    human = np.asarray(FORMS, dtype=object)[forms.form[order]]
    grids = state_grids(beliefs, p_l, forms)
    features = grids.features(m, t, o)

    # The choices: every (monologue, prefix k, object), the state after step k.
    n_objects = len(objects)
    choice_m = np.repeat(np.arange(len(monologues)), lengths * n_objects)
    choice_k = np.concatenate([np.repeat(np.arange(1, n + 1), n_objects) for n in lengths])
    choice_o = np.tile(np.arange(n_objects), int(lengths.sum()))
    targets = grids.features(choice_m, choice_k + 1, choice_o)

    both = FormFeatures(
        np.concatenate([features.matrix, targets.matrix]),
        np.concatenate([features.status, targets.status]),
    )
    both_groups = np.concatenate([m, choice_m])
    predicted, chosen = {}, {}
    for name in FORM_MODELS:
        out = leave_one_monologue_out(ESTIMATORS[name](), features, human, m, both, both_groups)
        predicted[name], chosen[name] = out[: len(m)], out[len(m) :]

    hits = {name: predicted[name] == human for name in FORM_MODELS}
    full_tree = FormTree().fit(features, human)
    first_human: dict[tuple[int, int, int], str] = {}
    for key, form in zip(zip(m.tolist(), t.tolist(), o.tolist(), strict=True), human, strict=True):
        first_human.setdefault(key, form)
    monologue_names = np.asarray(monologues, dtype=object)
    object_names = np.asarray(objects, dtype=object)
    predictions = tuple(
        {
            "monologue": monologue_names[m[i]],
            "utterance": int(t[i]),
            "object": object_names[o[i]],
            "form": human[i],
            "predicted": {name: predicted[name][i] for name in FORM_MODELS},
        }
        for i in range(len(m))
    )
    choices = tuple(
        {
            "monologue": monologue_names[choice_m[i]],
            "prefix": int(choice_k[i]),
            "object": object_names[choice_o[i]],
            "forms": {
                **{name: chosen[name][i] for name in FORM_MODELS},
                "human": first_human.get(
                    (int(choice_m[i]), int(choice_k[i]) + 1, int(choice_o[i]))
                ),
            },
        }
        for i in range(len(choice_m))
    )
    return ReferringForms(
        n=len(m),
        accuracy={name: accuracy(hits[name]) for name in FORM_MODELS},
        macro_f1={
            name: float(
                f1_score(list(human), list(predicted[name]), average="macro", zero_division=0)
            )
            for name in FORM_MODELS
        },
        confusion={name: form_confusion(human, predicted[name]) for name in FORM_MODELS},
        comparisons=tuple(compare_all(hits)),
        tree_rules=full_tree.rules(),
        tree=full_tree.to_dict(),
        predictions=predictions,
        choices=choices,
    )
