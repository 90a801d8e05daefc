"""The paper's Table 4 (McNemar chi2 and p) recomputed from its Table 2 contingency counts."""

import pytest

from modeling.engine.comparison import mcnemar_counts

# Pal, Zhu, Golden-Lasher, Swaminathan & Williams, "Givenness Hierarchy Theoretic Cognitive
# Status Filtering", CogSci 2020 (reference/cognitive-status-filtering-paper.tex).
# Table 2 ("Contingency Table entries for model pairs"): N_ss, N_sf, N_fs, N_ff.
# Table 4 ("McNemar's Test statistic and p-values"): chi2 to 3 decimals, p as printed.
PAPER = [
    ("U-model", "I-model", (104, 1, 0, 23), "0.000", "1.000"),
    ("U-model", "FSM", (89, 16, 15, 8), "0.000", "1.000"),
    ("U-model", "RB", (34, 71, 8, 15), "48.658", "<0.0001"),
    ("I-model", "FSM", (89, 15, 15, 9), "0.033", "0.8551"),
    ("I-model", "RB", (33, 71, 9, 15), "46.513", "<0.0001"),
    ("FSM", "RB", (34, 70, 8, 16), "47.705", "<0.0001"),
]


def _within_printed_digits(value: float, printed: str) -> bool:
    """Return whether value rounds to the printed figure (half a unit of its last digit)."""
    decimals = len(printed.split(".")[1])
    return abs(value - float(printed)) <= 0.5 * 10**-decimals + 1e-12


@pytest.mark.parametrize(("a", "b", "counts", "chi2", "p"), PAPER)
def test_table_4_from_table_3(a, b, counts, chi2, p):
    result = mcnemar_counts(*counts, a=a, b=b)
    assert _within_printed_digits(result.chi2, chi2)
    if p.startswith("<"):
        assert result.p < float(p[1:])
    else:
        assert _within_printed_digits(result.p, p)


def test_table_3_rows_sum_to_the_128_predictions():
    # Paper: 4 monologues x 4 utterances x 8 objects = 128 predictions per model.
    assert all(sum(counts) == 128 for *_, counts, _, _ in PAPER)


def test_design_example_u_vs_rb():
    # docs/design.md protocol step 12: "U vs RB: 71, 8 -> chi2 48.658".
    assert round(mcnemar_counts(34, 71, 8, 15).chi2, 3) == 48.658
