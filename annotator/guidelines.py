"""Render a researcher's guidelines as annotators see them, with the study texts' one renderer."""

from django.utils.safestring import SafeString

from studies.markdown import markdown_render


def render_guidelines(text: str) -> SafeString:
    """Return guidelines rendered from Markdown as safe HTML."""
    return markdown_render(text)
