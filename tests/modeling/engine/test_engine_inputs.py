"""Validation of DataFrames (as the web import calls it), with line numbers as in the CSV."""

import pandas as pd

from modeling.engine import evaluate, validate_inputs, validate_linguistic

LINGUISTIC = pd.DataFrame(
    [(1, t, o, 1.0, 0.0, 0.0) for t in (1, 2) for o in (10, 20)],
    columns=["monologue", "utterance", "object", "N", "M", "T"],
)


def _responses(q2_values, q1="10"):
    return pd.DataFrame(
        {
            "participant": [f"p{i}" for i in range(len(q2_values))],
            "monologue": ["1"] * len(q2_values),
            "prefix": [1] * len(q2_values),
            "q1": [q1] * len(q2_values),
            "q2": q2_values,
            "attention_passed": [True] * len(q2_values),
        }
    )


def test_dataframes_with_numeric_ids_and_list_q2_are_valid():
    responses = _responses([["10", "20"], "20", None, []])
    assert validate_inputs(LINGUISTIC, responses) == []
    result = evaluate(LINGUISTIC, responses, bootstrap=0).to_dict()
    assert result["objects"] == ["10", "20"]
    assert result["predictions"][0]["crowd"] == [4, 0, 0]


def test_problems_name_the_csv_line_of_the_row():
    responses = _responses(["10;10", "30", "20 ; 10"])
    assert validate_inputs(LINGUISTIC, responses, responses_source="r.csv") == [
        "r.csv:2: q2 lists object '10' twice",
        "r.csv:3: q2 names unknown object '30'",
    ]


def test_nobody_passing_the_attention_check_is_a_problem():
    responses = _responses(["10"]).assign(attention_passed="false")
    assert validate_inputs(LINGUISTIC, responses) == [
        "responses.csv:1: no participant passed the attention check"
    ]


def test_linguistic_alone():
    assert validate_linguistic(LINGUISTIC) == []
    bad = LINGUISTIC.copy()
    bad.loc[1, "N"] = -1
    bad.loc[2, "utterance"] = 0
    assert validate_linguistic(bad) == [
        "linguistic.csv:3: N '-1.0' is negative",
        "linguistic.csv:4: utterance '0' is not a positive integer",
    ]


def test_read_table_gives_the_same_rows_and_lines_with_or_without_quotes(tmp_path):
    from modeling.engine.io import read_table

    plain = "a,b\r\n1,x\r\n\r\n2,y\n3,\n"
    quoted = 'a,b\r\n1,"x"\r\n\r\n2,y\n3,\n'
    frames = []
    for name, text in (("plain.csv", plain), ("quoted.csv", quoted)):
        (tmp_path / name).write_bytes(text.encode())
        frames.append(read_table(tmp_path / name))
    for frame in frames:
        assert frame.to_dict("list") == {"a": ["1", "2", "3"], "b": ["x", "y", ""]}
        assert list(frame.index) == [2, 4, 5]
