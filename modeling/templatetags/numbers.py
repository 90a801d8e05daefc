"""Template filters that write the report's numbers: percentages, p-values, fixed places."""

from collections.abc import Iterable

from django import template

from modeling.engine import report

# Each filter writes a number as the engine's report.md does, so that the page and the file agree.
register = template.Library()


@register.filter
def fixed(value: float | None, places: int = 3) -> str:
    """Write value with a fixed number of decimal places."""
    return report.fixed(value, int(places))


@register.filter
def percent(value: float | None, places: int = 2) -> str:
    """Write a proportion as a percentage, without the sign."""
    return report.percent(value, int(places))


@register.filter
def percent_range(interval: tuple[float, float] | None, places: int = 2) -> str:
    """Write an interval of proportions as "low to high" in percent."""
    if not interval:
        return report.percent(None)
    low, high = interval
    return f"{report.percent(low, int(places))} to {report.percent(high, int(places))}"


@register.filter
def signed(value: float, places: int = 2) -> str:
    """Write value with its sign, + included, and a fixed number of decimal places."""
    return f"{value:+.{int(places)}f}"


@register.filter
def pvalue(value: float | None) -> str:
    """Write a p-value to four places, or as below 0.0001."""
    return report.pvalue(value)


@register.filter
def slashed(values: Iterable, places: int | None = None) -> str:
    """Join values with "/", each to places decimal places if given."""
    if places is None:
        return "/".join(str(v) for v in values)
    return "/".join(report.fixed(v, int(places)) for v in values)
