"""Template filter rendering a study's Markdown texts (consent, guidelines) the one way."""

from django import template
from django.utils.safestring import SafeString

from studies.markdown import markdown_render

register = template.Library()


@register.filter(name="markdown")
def markdown(text: str) -> SafeString:
    """Return text rendered from Markdown as safe HTML."""
    return markdown_render(text)
