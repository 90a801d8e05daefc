"""The intrinsic size of scene images is read from the file itself."""

import struct
import zlib

import pytest

from studies.images import ImageError, image_size


def png(width: int, height: int) -> bytes:
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunk = b"IHDR" + header
    return (
        b"\x89PNG\r\n\x1a\n"
        + struct.pack(">I", len(header))
        + chunk
        + struct.pack(">I", zlib.crc32(chunk))
    )


def test_png_size():
    assert image_size(png(640, 480)) == (640, 480)


def test_svg_size_from_width_and_height():
    assert image_size(b'<svg xmlns="http://www.w3.org/2000/svg" width="800px" height="500"/>') == (
        800,
        500,
    )


def test_svg_size_from_viewbox():
    svg = b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1024 768"/>'
    assert image_size(svg) == (1024, 768)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"GIF89a....", "neither a PNG nor a well-formed SVG"),
        (b"<html></html>", "the XML root is <html>, not <svg>"),
        (b'<svg xmlns="http://www.w3.org/2000/svg"/>', "neither width/height nor a viewBox"),
        (b"\x89PNG\r\n\x1a\n\x00", "truncated PNG header"),
    ],
)
def test_unreadable_images_are_refused(data, message):
    with pytest.raises(ImageError, match=message):
        image_size(data, "scene")
