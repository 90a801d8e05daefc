"""Read the intrinsic pixel size of the scene images a study may use (SVG, PNG)."""

import re
import struct
from xml.etree import ElementTree

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class ImageError(ValueError):
    """The file is not an SVG or PNG image whose size can be read."""


def _svg_length(value: str | None) -> float | None:
    if not value:
        return None
    match = re.fullmatch(r"\s*([0-9.]+)\s*(px)?\s*", value)
    return float(match.group(1)) if match else None


def image_size(data: bytes, name: str = "image") -> tuple[int, int]:
    """Return (width, height) of a PNG or SVG image given as bytes."""
    if data.startswith(PNG_SIGNATURE):
        if len(data) < 24 or data[12:16] != b"IHDR":
            raise ImageError(f"{name}: truncated PNG header")
        width, height = struct.unpack(">II", data[16:24])
        return width, height
    try:
        root = ElementTree.fromstring(data)
    except ElementTree.ParseError as error:
        raise ImageError(f"{name}: neither a PNG nor a well-formed SVG ({error})") from None
    if not root.tag.endswith("svg"):
        raise ImageError(f"{name}: the XML root is <{root.tag}>, not <svg>")
    width, height = _svg_length(root.get("width")), _svg_length(root.get("height"))
    if (width is None or height is None) and root.get("viewBox"):
        parts = root.get("viewBox", "").replace(",", " ").split()
        if len(parts) == 4:
            width, height = float(parts[2]), float(parts[3])
    if not width or not height:
        raise ImageError(f"{name}: the SVG has neither width/height nor a viewBox")
    return round(width), round(height)
