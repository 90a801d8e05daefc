"""The template filters that write the report's numbers."""

import pytest
from django.template import Context, Template


def _render(text: str, **context) -> str:
    return Template("{% load numbers %}" + text).render(Context(context))


@pytest.mark.parametrize(
    ("text", "value", "written"),
    [
        ("{{ v|percent }}", 0.82031, "82.03"),
        ("{{ v|percent:1 }}", 0.82031, "82.0"),
        ("{{ v|percent }}", None, "n/a"),
        ("{{ v|percent_range }}", (0.5, 0.75), "50.00 to 75.00"),
        ("{{ v|percent_range }}", None, "n/a"),
        ("{{ v|pvalue }}", 0.85514, "0.8551"),
        ("{{ v|pvalue }}", 3e-9, "&lt;0.0001"),
        ("{{ v|pvalue }}", None, "n/a"),
        ("{{ v|fixed }}", 48.6581, "48.658"),
        ("{{ v|fixed:1 }}", 7.25, "7.2"),
        ("{{ v|fixed:0 }}", 1.0, "1"),
        ("{{ v|signed:2 }}", 1.5, "+1.50"),
        ("{{ v|signed:2 }}", -0.25, "-0.25"),
        ("{{ v|slashed }}", [3, 0, 1], "3/0/1"),
        ("{{ v|slashed:2 }}", [0.1, 0.2, 0.7], "0.10/0.20/0.70"),
    ],
)
def test_a_filter_writes_a_number_as_the_report_does(text, value, written):
    assert _render(text, v=value) == written
