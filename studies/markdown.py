"""The one Markdown renderer of a study's texts: consent for participants, guidelines for annotators."""

from functools import cache

from django.utils.safestring import SafeString, mark_safe
from markdown_it import MarkdownIt

# Pages put their own title in h1 and their sections in h2, so a text's headings start at h3.
HEADING_SHIFT = 2


@cache
def _parser() -> MarkdownIt:
    # CommonMark with raw HTML off: every "<" the researcher types is shown, never parsed.
    # Images are off too: a text may not make a participant's browser load anything.
    parser = MarkdownIt("commonmark", {"html": False}).disable("image")

    def heading(renderer, tokens, index, options, env):
        token = tokens[index]
        level = min(int(token.tag[1]) + HEADING_SHIFT, 6)
        token.tag = f"h{level}"
        return renderer.renderToken(tokens, index, options, env)

    def link_open(renderer, tokens, index, options, env):
        # A link must not lose the participant's place in the study, nor hand it the page.
        tokens[index].attrSet("target", "_blank")
        tokens[index].attrSet("rel", "noopener noreferrer")
        return renderer.renderToken(tokens, index, options, env)

    parser.add_render_rule("heading_open", heading)
    parser.add_render_rule("heading_close", heading)
    parser.add_render_rule("link_open", link_open)
    return parser


def markdown_render(text: str) -> SafeString:
    """Return text rendered from Markdown as safe HTML (raw HTML escaped, unsafe links dropped)."""
    # markdown-it escapes every piece of text and refuses javascript:, vbscript: and data: links.
    return mark_safe(_parser().render(text or ""))
