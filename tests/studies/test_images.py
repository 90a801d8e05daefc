"""Images are checked by their content (PNG, JPEG, SVG without active content) and sized."""

import zlib

import pytest

from studies.images import MAX_IMAGE_PIXELS, ImageError, image_check
from tests.media import png_claiming, raster

SVG_OPEN = '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink"'


def svg(body: str = "", attributes: str = 'width="400" height="300"') -> bytes:
    return f"{SVG_OPEN} {attributes}>{body}</svg>".encode()


def damaged_png() -> bytes:
    """Return a real PNG with one byte of its picture data changed (its checksum then fails)."""
    data = bytearray(raster(8, 8, "PNG"))
    data[data.index(b"IDAT") + 6] ^= 0xFF
    return bytes(data)


def png_with_picture_data(data: bytes, picture: bytes) -> bytes:
    """Return the PNG data with its one IDAT chunk's content replaced, its checksum made right."""
    start = data.index(b"IDAT") - 4
    length = int.from_bytes(data[start : start + 4], "big")
    end = start + 12 + length
    chunk = b"IDAT" + picture
    return (
        data[:start]
        + len(picture).to_bytes(4, "big")
        + chunk
        + zlib.crc32(chunk).to_bytes(4, "big")
        + data[end:]
    )


def png_picture_data(data: bytes) -> bytes:
    start = data.index(b"IDAT")
    return data[start + 4 : start + 4 + int.from_bytes(data[start - 4 : start], "big")]


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda picture: picture[: len(picture) // 2], "image file is truncated"),
        (lambda picture: b"\x78\x9c" + bytes(range(256)), "broken data stream"),
    ],
    ids=["cut-short", "not-deflate"],
)
def test_png_whose_checksums_hold_but_whose_pixels_do_not_decode_is_refused(damage, reason):
    data = raster(64, 64, "PNG")
    damaged = png_with_picture_data(data, damage(png_picture_data(data)))
    with pytest.raises(ImageError, match=rf"^x\.png: a damaged PNG image \({reason}"):
        image_check(damaged, "x.png")


def test_jpeg_cut_short_is_refused():
    data = raster(64, 64, "JPEG")
    with pytest.raises(ImageError, match=r"^x\.jpg: a damaged JPEG image"):
        image_check(data[: len(data) // 2], "x.jpg")


def test_png_size():
    assert image_check(raster(640, 480, "PNG"), "scene.png") == (640, 480)


def test_jpeg_size():
    assert image_check(raster(320, 200, "JPEG"), "photo.jpg") == (320, 200)
    assert image_check(raster(320, 200, "JPEG"), "photo.JPEG") == (320, 200)


def test_svg_size_from_width_and_height():
    assert image_check(svg(attributes='width="800px" height="500"'), "s.svg") == (800, 500)


def test_svg_size_from_viewbox():
    assert image_check(svg(attributes='viewBox="0 0 1024 768"'), "s.svg") == (1024, 768)


def test_drawing_programs_svg_is_accepted():
    """Styles, gradients, local references, inline pictures and a bare DOCTYPE are inert."""
    body = (
        "<style>.a{fill:url(#g)}</style><defs><linearGradient id='g'/></defs>"
        "<rect class='a' width='10' height='10' style='fill: url( \"#g\" )'/>"
        "<use xlink:href='#g'/><image href='data:image/png;base64,iVBORw0KGgo='/>"
        "<metadata><rdf:RDF xmlns:rdf='http://www.w3.org/1999/02/22-rdf-syntax-ns#'/></metadata>"
    )
    data = b'<?xml version="1.0" encoding="UTF-8"?>\n<!DOCTYPE svg>\n' + svg(body)
    assert image_check(data, "s.svg") == (400, 300)


@pytest.mark.parametrize(
    "doctype",
    [
        '<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
        '"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd">',
        '<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.0//EN" '
        '"http://www.w3.org/TR/2001/REC-SVG-20010904/DTD/svg10.dtd">',
    ],
    ids=["svg-1.1", "svg-1.0"],
)
def test_the_w3c_svg_doctype_that_drawing_programs_write_is_accepted(doctype):
    """The W3C's own SVG DTD, which Illustrator and others write, is named but never loaded."""
    data = f'<?xml version="1.0"?>\n{doctype}\n'.encode() + svg()
    assert image_check(data, "s.svg") == (400, 300)


@pytest.mark.parametrize(
    ("doctype", "reference"),
    [
        (
            '<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" "http://example.org/svg11.dtd">',
            "http://example.org/svg11.dtd",
        ),
        (
            '<!DOCTYPE svg PUBLIC "-//W3C//DTD SVG 1.1//EN" '
            '"http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd" [<!ELEMENT svg ANY>]>',
            "http://www.w3.org/Graphics/SVG/1.1/DTD/svg11.dtd",
        ),
        ('<!DOCTYPE svg SYSTEM "file:///etc/passwd">', "file:///etc/passwd"),
        ('<!DOCTYPE svg SYSTEM "other.dtd" [<!ELEMENT svg ANY>]>', "other.dtd"),
    ],
    ids=["public-elsewhere", "w3c-with-internal-subset", "system", "system-and-internal-subset"],
)
def test_svg_naming_an_external_dtd_is_refused(doctype, reference):
    """A DOCTYPE naming another file is a reference to it, refused like every other."""
    data = f'<?xml version="1.0"?>\n{doctype}\n'.encode() + svg()
    with pytest.raises(ImageError) as error:
        image_check(data, "s.svg")
    assert str(error.value) == (
        f"s.svg: the SVG's <!DOCTYPE> refers to the external DTD {reference!r}; "
        "an SVG may not load other files (delete the <!DOCTYPE …> line)"
    )


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("<script>alert(document.cookie)</script>", "holds a <script> element"),
        ("<rect onload='alert(1)'/>", "holds an event handler onload= on <rect>"),
        ("<g ONCLICK='alert(1)'/>", "holds an event handler onclick= on <g>"),
        ("<foreignObject><p>x</p></foreignObject>", "holds a <foreignObject> element"),
        (
            "<h:script xmlns:h='http://www.w3.org/1999/xhtml'>alert(1)</h:script>",
            "holds a <script> element",
        ),
        ("<h:p xmlns:h='http://www.w3.org/1999/xhtml'>x</h:p>", "holds a <p> element"),
        ("<a href='javascript:alert(1)'><text>x</text></a>", "refers to 'javascript:alert(1)'"),
        ("<a xlink:href='https://example.org/'/>", "refers to 'https://example.org/' from <a>"),
        ("<image href='https://example.org/t.png'/>", "refers to 'https://example.org/t.png'"),
        ("<image href='data:text/html,&lt;script>x&lt;/script>'/>", "refers to 'data:text/html"),
        ("<use href='other.svg#a'/>", "refers to 'other.svg#a' from <use>"),
        (
            "<a><set attributeName='href' to='javascript:alert(1)'/></a>",
            "animates the attribute 'href'",
        ),
        ("<rect style='fill:url(https://example.org/x)'/>", "refers to another file in style="),
        ("<rect fill='url(//example.org/x#a)'/>", "refers to another file in fill="),
        ("<style>@import 'https://example.org/x.css';</style>", "loads another file"),
        ("<style>rect{background:url(x.png)}</style>", "loads another file"),
        ("<iframe src='https://example.org'/>", "holds a <iframe> element"),
    ],
)
def test_svg_with_active_content_is_refused(body, message):
    with pytest.raises(ImageError, match="could run script or load other files") as error:
        image_check(svg(body), "scene.svg")
    assert message in str(error.value)
    assert str(error.value).startswith("scene.svg: the SVG ")


def test_svg_with_a_style_sheet_instruction_is_refused():
    data = b'<?xml-stylesheet href="https://example.org/x.xsl" type="text/xsl"?>' + svg()
    with pytest.raises(ImageError, match="processing instruction <\\?xml-stylesheet"):
        image_check(data, "s.svg")


def test_svg_entities_are_not_expanded():
    data = b'<!DOCTYPE svg [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;">]>' + svg(
        "<text>&b;</text>"
    )
    with pytest.raises(ImageError, match="declares XML entities, which are refused"):
        image_check(data, "s.svg")


@pytest.mark.parametrize(
    ("data", "name", "message"),
    [
        (b"GIF89a....", "scene.gif", "an image must be one of .jpeg, .jpg, .png, .svg"),
        (b"<html><script>alert(1)</script></html>", "x.html", "an image must be one of"),
        (b"<html></html>", "x.svg", "the XML root is <html>, not an SVG <svg> element"),
        (b"<svg", "x.svg", "not a well-formed SVG"),
        (b'<svg width="4" height="4"/>', "x.svg", 'the <svg> root lacks xmlns="http://www.w3.org'),
        (svg(attributes=""), "x.svg", "neither width/height in px nor a viewBox"),
        (b"\x89PNG\r\n\x1a\n\x00", "x.png", "the file's content is not a PNG image"),
        (raster(10, 10, "JPEG"), "x.png", "the file's content is not a PNG image"),
        (raster(10, 10, "PNG"), "x.jpg", "the file's content is not a JPEG image"),
        (svg(), "x.png", "the file's content is not a PNG image"),
        (damaged_png(), "x.png", "a damaged PNG image"),
        (svg(attributes='width="99999999999" height="10"'), "x.svg", "99999999999 x 10 px"),
        (svg(attributes='width="400" height="0.4"'), "x.svg", "at least 1 px each way"),
        (svg(attributes='width="1.2.3" height="10"'), "x.svg", "neither width/height in px"),
    ],
)
def test_unreadable_or_wrong_images_are_refused(data, name, message):
    with pytest.raises(ImageError, match="^" + name.replace(".", r"\.")) as error:
        image_check(data, name)
    assert message in str(error.value)


def test_pixel_bombs_are_refused_before_decoding():
    """A PNG claiming 2**31 - 1 px square, padded to look real, is refused by its header."""
    bomb = png_claiming(2**31 - 1, 2**31 - 1, padding=1024 * 1024)
    with pytest.raises(ImageError, match=f"more than {MAX_IMAGE_PIXELS:,} pixels"):
        image_check(bomb, "bomb.png")
    side = int(MAX_IMAGE_PIXELS**0.5) + 1
    with pytest.raises(ImageError, match=f"{side} x {side} px; at most {MAX_IMAGE_PIXELS:,}"):
        image_check(png_claiming(side, side), "big.png")


def test_oversized_files_are_refused():
    data = raster(10, 10) + bytes(20 * 1024 * 1024)
    with pytest.raises(ImageError, match=r"x\.png: the file is larger than 20 MB"):
        image_check(data, "x.png")
