"""Pal et al. (2020)'s published results, each from the table of the paper that prints it.

The paper is Pal, Zhu, Golden-Lasher, Swaminathan & Williams, "Givenness Hierarchy Theoretic
Cognitive Status Filtering", CogSci 2020 (docs/design.md, "The paper"); the report, its figures
and the annotators' agreement page show these beside a study's own numbers, for orientation.
"""

# Table 1, "Accuracy measure of each model", of 128 predictions: the paper prints the
# percentages 82.03, 81.25, 81.25 and 32.81, which these counts give.
N_PREDICTIONS = 128
CORRECT = {"csf_uniform": 105, "csf_informed": 104, "fsm": 104, "random": 42}

# Table 2, "Contingency Table entries for model pairs" (N_ss, N_sf, N_fs, N_ff), then Table 4,
# "McNemar's Test statistic and p-values" (chi-squared, p) as printed. Figure 3, "Comparison
# between models", draws the same pairs' N_ss and N_fs.
COMPARISONS = {
    ("csf_uniform", "csf_informed"): (104, 1, 0, 23, "0.000", "1.000"),
    ("csf_uniform", "fsm"): (89, 16, 15, 8, "0.000", "1.000"),
    ("csf_uniform", "random"): (34, 71, 8, 15, "48.658", "<0.0001"),
    ("csf_informed", "fsm"): (89, 15, 15, 9, "0.033", "0.8551"),
    ("csf_informed", "random"): (33, 71, 9, 15, "46.513", "<0.0001"),
    ("fsm", "random"): (34, 70, 8, 16, "47.705", "<0.0001"),
}

# The FSM the paper evaluates follows the GH coding protocol's heuristics as DIARC does: variant
# W of modeling.engine.fsm.
FSM_VARIANT = "W"

# The three annotators' agreement, Fleiss' kappa (the footnote on the annotation procedure).
FLEISS_KAPPA = 0.37


def accuracy_percent(model: str) -> float:
    """Return Table 1's accuracy of model in percent."""
    return 100 * CORRECT[model] / N_PREDICTIONS
