"""Check the images a study may show (PNG, JPEG, SVG) by their content and read their size."""

import io
import re
import warnings
from pathlib import PurePosixPath
from xml.etree.ElementTree import ParseError

from defusedxml import DefusedXmlException, DTDForbidden
from defusedxml.ElementTree import DefusedXMLParser, iterparse
from PIL import Image, UnidentifiedImageError

# The formats a study's images may have, by file name suffix; the media view serves each with
# its own type and anything else as a download.
IMAGE_TYPES = {
    ".png": "image/png",
    ".jpg": "image/jpeg",
    ".jpeg": "image/jpeg",
    ".svg": "image/svg+xml",
}
_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".svg": "SVG"}
# A 48-megapixel photograph fits; a header claiming more is refused before anything is decoded.
MAX_IMAGE_PIXELS = 50_000_000
MAX_IMAGE_BYTES = 20 * 1024 * 1024

SVG_NAMESPACE = "http://www.w3.org/2000/svg"
XHTML_NAMESPACE = "http://www.w3.org/1999/xhtml"
# Elements that run script, embed other documents or replace the page's own base URL.
_ACTIVE_ELEMENTS = {
    "script", "foreignobject", "iframe", "embed", "object", "frame", "frameset",
    "handler", "listener", "base", "link", "meta",
}  # fmt: skip
_ANIMATIONS = {"set", "animate", "animatemotion", "animatetransform", "discard"}
# Inline raster pictures, as drawing programs embed them, are the only data the SVG may carry.
_INLINE_RASTER = re.compile(r"data:image/(png|jpeg|gif|webp);base64,", re.IGNORECASE)
# The start of every url(...) target, closed or not, as a browser would read it.
_CSS_URL = re.compile(r"url\(\s*['\"]?\s*([^'\")\s]*)", re.IGNORECASE)
_LENGTH = re.compile(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*(px)?\s*")


class ImageError(ValueError):
    """The file is not an image a study may show; the message says why."""


def image_check(data: bytes, name: str = "image") -> tuple[int, int]:
    """Return (width, height) of an accepted PNG, JPEG or SVG image, or raise ImageError."""
    suffix = PurePosixPath(name).suffix.lower()
    if suffix not in _FORMATS:
        raise ImageError(f"{name}: an image must be one of {', '.join(sorted(IMAGE_TYPES))}")
    if len(data) > MAX_IMAGE_BYTES:
        raise ImageError(f"{name}: the file is larger than {MAX_IMAGE_BYTES // 2**20} MB")
    expected = _FORMATS[suffix]
    width, height = (
        _svg_size(data, name) if expected == "SVG" else _raster_size(data, name, expected)
    )
    if width < 1 or height < 1:
        raise ImageError(
            f"{name}: the image is {_px(width)} x {_px(height)} px; "
            "it must be at least 1 px each way"
        )
    if width * height > MAX_IMAGE_PIXELS:
        raise ImageError(
            f"{name}: the image is {_px(width)} x {_px(height)} px; at most "
            f"{MAX_IMAGE_PIXELS:,} pixels are accepted"
        )
    return round(width), round(height)


def _px(value: float) -> str:
    return f"{value:.2f}".rstrip("0").rstrip(".")


def _raster_size(data: bytes, name: str, expected: str) -> tuple[int, int]:
    try:
        with warnings.catch_warnings():
            # Sizes are held to MAX_IMAGE_PIXELS by the caller, Pillow's warning would repeat it.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data), formats=[expected]) as image:
                size = image.size
                if size[0] * size[1] > MAX_IMAGE_PIXELS:
                    return size  # The caller refuses it by its size; nothing is decoded.
                image.verify()
            # verify() checks the chunks' checksums only: picture data that is cut short or does
            # not inflate, behind correct checksums, shows only when the pixels are decoded.
            with Image.open(io.BytesIO(data), formats=[expected]) as image:
                image.load()
    except Image.DecompressionBombError:
        raise ImageError(
            f"{name}: the image claims more than {MAX_IMAGE_PIXELS:,} pixels, the most accepted"
        ) from None
    except UnidentifiedImageError:
        raise ImageError(f"{name}: the file's content is not a {expected} image") from None
    except (OSError, SyntaxError, ValueError) as error:
        raise ImageError(f"{name}: a damaged {expected} image ({error})") from None
    return size


# The W3C's own SVG DTDs, which drawing programs write into every file they save: no browser or
# parser here loads them (nor any DTD), so naming one loads nothing; any other DTD is refused.
W3C_SVG_DOCTYPES = frozenset(
    {
        ("-//W3C//DTD SVG 1.0//EN", "http://www.w3.org/TR/2001/REC-SVG-20010904/DTD/svg10.dtd"),
        ("-//W3C//DTD SVG 1.1//EN", "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd"),
    }
)


class _SvgParser(DefusedXMLParser):
    """An XML parser refusing entities and a DOCTYPE that names an external DTD."""

    def __init__(self) -> None:
        super().__init__(forbid_dtd=True)

    def defused_start_doctype_decl(self, name, sysid, pubid, has_internal_subset) -> None:
        """Refuse a DOCTYPE naming a DTD other than the W3C's SVG DTDs; <!DOCTYPE svg> is inert."""
        if (sysid or pubid) and ((pubid, sysid) not in W3C_SVG_DOCTYPES or has_internal_subset):
            raise DTDForbidden(name, sysid, pubid)


def _svg_size(data: bytes, name: str) -> tuple[float, float]:
    root = None
    try:
        for event, element in iterparse(
            io.BytesIO(data), events=("start", "pi"), parser=_SvgParser()
        ):
            if event == "pi":
                raise ImageError(
                    f"{name}: the SVG holds a processing instruction <?{element.text}?>; "
                    "an SVG may not load style sheets or other files"
                )
            if root is None:
                root = element
    except DTDForbidden as error:
        reference = error.sysid or error.pubid
        raise ImageError(
            f"{name}: the SVG's <!DOCTYPE> refers to the external DTD {reference[:80]!r}; "
            "an SVG may not load other files (delete the <!DOCTYPE …> line)"
        ) from None
    except DefusedXmlException:
        raise ImageError(f"{name}: the SVG declares XML entities, which are refused") from None
    except ParseError as error:
        raise ImageError(f"{name}: not a well-formed SVG ({error})") from None
    if root is None or root.tag != f"{{{SVG_NAMESPACE}}}svg":
        tag = root.tag.split("}")[-1] if root is not None else "nothing"
        if tag == "svg":
            raise ImageError(
                f'{name}: the <svg> root lacks xmlns="{SVG_NAMESPACE}", so browsers would not '
                "draw it"
            )
        raise ImageError(f"{name}: the XML root is <{tag}>, not an SVG <svg> element")
    for element in root.iter():
        problem = _active_content(element)
        if problem:
            raise ImageError(
                f"{name}: the SVG {problem}; such an SVG could run script or load other files"
            )
    width, height = _svg_length(root.get("width")), _svg_length(root.get("height"))
    if (width is None or height is None) and root.get("viewBox"):
        parts = root.get("viewBox", "").replace(",", " ").split()
        if len(parts) == 4:
            width, height = _svg_length(parts[2]), _svg_length(parts[3])
    if width is None or height is None:
        raise ImageError(f"{name}: the SVG has neither width/height in px nor a viewBox")
    return width, height


def _svg_length(value: str | None) -> float | None:
    match = _LENGTH.fullmatch(value or "")
    return float(match.group(1)) if match else None


def _active_content(element) -> str | None:
    """Return what in element could run script or fetch a file, or None when it is inert."""
    namespace, _, local = element.tag.rpartition("}")
    local = local.lower()
    if namespace.lstrip("{") == XHTML_NAMESPACE or local in _ACTIVE_ELEMENTS:
        return f"holds a <{element.tag.split('}')[-1]}> element"
    for key, value in element.attrib.items():
        attribute = key.split("}")[-1].lower()
        if attribute.startswith("on"):
            return f"holds an event handler {attribute}= on <{local}>"
        if attribute == "href" and value.strip() and not _local_reference(value):
            return f"refers to {value[:80]!r} from <{local}>"
        if local in _ANIMATIONS and attribute == "attributename":
            target = value.split(":")[-1].lower()
            if target == "href" or target.startswith("on"):
                return f"animates the attribute {value!r}"
        if not _css_references_are_local(value):
            return f"refers to another file in {attribute}= on <{local}>"
    if local == "style" and element.text:
        text = element.text
        if "@import" in text.lower() or not _css_references_are_local(text):
            return "loads another file from its <style>"
    return None


def _local_reference(value: str) -> bool:
    value = value.strip()
    return value.startswith("#") or bool(_INLINE_RASTER.match(value))


def _css_references_are_local(text: str) -> bool:
    return all(_local_reference(match.group(1)) for match in _CSS_URL.finditer(text))
