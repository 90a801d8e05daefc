"""Tiny real media files for the tests, written byte by byte: silent MP3, M4A and WAV, PNG, JPEG."""

import io
import struct
import wave
import zlib

from PIL import Image

# MPEG-1 Layer III, 32 kbit/s, 48 kHz, mono, no CRC: every frame is 96 bytes and lasts 1152
# samples (24 ms). All-zero side information and main data decode as silence.
_MP3_HEADER = bytes([0xFF, 0xFB, 0x14, 0xC0])
_MP3_FRAME = _MP3_HEADER + bytes(96 - len(_MP3_HEADER))
# One AAC-LC frame of silence (1024 samples, mono): a single channel element with global gain
# 0 and no scale factor bands, then the END element.
_AAC_SILENT_FRAME = bytes([0x00, 0x00, 0x00, 0x07])
_AAC_RATE = 44100


def mp3_silence(seconds: float) -> bytes:
    """Return a constant-bitrate MP3 of about seconds of silence (a multiple of 24 ms)."""
    return _MP3_FRAME * round(seconds / 0.024)


def _box(kind: bytes, *parts: bytes) -> bytes:
    payload = b"".join(parts)
    return struct.pack(">I", 8 + len(payload)) + kind + payload


def _full_box(kind: bytes, version_flags: int, *parts: bytes) -> bytes:
    return _box(kind, struct.pack(">I", version_flags), *parts)


def _descriptor(tag: int, payload: bytes) -> bytes:
    return bytes([tag, len(payload)]) + payload


_MATRIX = struct.pack(">9I", 0x10000, 0, 0, 0, 0x10000, 0, 0, 0, 0x40000000)


def m4a_silence(seconds: float) -> bytes:
    """Return an MPEG-4 audio file (AAC-LC, mono, 44.1 kHz) of about seconds of silence."""
    frames = max(1, round(seconds * _AAC_RATE / 1024))
    samples = frames * 1024
    duration_ms = round(1000 * samples / _AAC_RATE)
    ftyp = _box(b"ftyp", b"M4A ", struct.pack(">I", 0), b"M4A isommp42")
    esds = _full_box(
        b"esds",
        0,
        _descriptor(
            3,
            struct.pack(">HB", 1, 0)
            + _descriptor(
                4,
                bytes([0x40, 0x15])
                + (0).to_bytes(3, "big")
                + struct.pack(">II", 32000, 32000)
                + _descriptor(5, bytes([0x12, 0x08])),  # AAC-LC, 44.1 kHz, 1 channel
            )
            + _descriptor(6, b"\x02"),
        ),
    )
    mp4a = _box(
        b"mp4a",
        bytes(6),
        struct.pack(">H", 1),
        bytes(8),
        struct.pack(">HHHH", 1, 16, 0, 0),
        struct.pack(">I", _AAC_RATE << 16),
        esds,
    )

    def moov(chunk_offset: int) -> bytes:
        stbl = _box(
            b"stbl",
            _full_box(b"stsd", 0, struct.pack(">I", 1), mp4a),
            _full_box(b"stts", 0, struct.pack(">III", 1, frames, 1024)),
            _full_box(b"stsc", 0, struct.pack(">IIII", 1, 1, frames, 1)),
            _full_box(b"stsz", 0, struct.pack(">II", len(_AAC_SILENT_FRAME), frames)),
            _full_box(b"stco", 0, struct.pack(">II", 1, chunk_offset)),
        )
        minf = _box(
            b"minf",
            _full_box(b"smhd", 0, bytes(4)),
            _box(b"dinf", _full_box(b"dref", 0, struct.pack(">I", 1), _full_box(b"url ", 1))),
            stbl,
        )
        mdia = _box(
            b"mdia",
            _full_box(b"mdhd", 0, struct.pack(">IIIIHH", 0, 0, _AAC_RATE, samples, 0x55C4, 0)),
            _full_box(b"hdlr", 0, bytes(4), b"soun", bytes(12), b"SoundHandler\0"),
            minf,
        )
        tkhd = _full_box(
            b"tkhd",
            7,
            struct.pack(">IIIII", 0, 0, 1, 0, duration_ms),
            bytes(8),
            struct.pack(">hhhH", 0, 0, 0x0100, 0),
            _MATRIX,
            struct.pack(">II", 0, 0),
        )
        mvhd = _full_box(
            b"mvhd",
            0,
            struct.pack(">IIIIIH", 0, 0, 1000, duration_ms, 0x10000, 0x0100),
            bytes(10),
            _MATRIX,
            bytes(24),
            struct.pack(">I", 2),
        )
        return _box(b"moov", mvhd, _box(b"trak", tkhd, mdia))

    # The chunk offset points into mdat, after ftyp, moov and mdat's own 8-byte header.
    offset = len(ftyp) + len(moov(0)) + 8
    return ftyp + moov(offset) + _box(b"mdat", _AAC_SILENT_FRAME * frames)


def wav_silence(seconds: float, rate: int = 8000) -> bytes:
    """Return a 16-bit mono WAV file of seconds of silence."""
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(rate)
        wav.writeframes(b"\0\0" * round(seconds * rate))
    return buffer.getvalue()


def _png_chunk(kind: bytes, payload: bytes) -> bytes:
    return (
        struct.pack(">I", len(payload))
        + kind
        + payload
        + struct.pack(">I", zlib.crc32(kind + payload))
    )


def png_claiming(width: int, height: int, padding: int = 0) -> bytes:
    """Return a well-formed PNG whose header claims width x height, with little picture data."""
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + _png_chunk(b"IHDR", header)
        + _png_chunk(b"IDAT", zlib.compress(bytes(64 + padding)))
        + _png_chunk(b"IEND", b"")
    )


def raster(width: int, height: int, image_format: str = "PNG") -> bytes:
    """Return a real, decodable PNG or JPEG picture of width x height."""
    buffer = io.BytesIO()
    Image.new("RGB", (width, height), "#88aacc").save(buffer, format=image_format)
    return buffer.getvalue()


def _ebml(element: int, payload: bytes = b"", *, unknown_size: bool = False) -> bytes:
    """Return one EBML element: its id, its size (8 bytes, or "unknown") and its payload."""
    ident = element.to_bytes((element.bit_length() + 7) // 8, "big")
    size = (
        b"\x01\xff\xff\xff\xff\xff\xff\xff"
        if unknown_size
        else ((1 << 56 | len(payload)).to_bytes(8, "big"))
    )
    return ident + size + payload


def _ebml_uint(element: int, value: int) -> bytes:
    return _ebml(element, value.to_bytes(max(1, (value.bit_length() + 7) // 8), "big"))


def webm_audio(
    seconds: float, *, stated_duration: bool = False, live: bool = True, frame_ms: int = 20
) -> bytes:
    """Return a WebM file with one Opus track of seconds of (undecodable) audio frames.

    live=True writes what Chromium's MediaRecorder writes: Segment and Clusters of unknown size
    and no Duration, so only the block timestamps tell the length; stated_duration adds one.
    """
    header = _ebml(
        0x1A45DFA3,
        _ebml_uint(0x4286, 1) + _ebml(0x4282, b"webm") + _ebml_uint(0x4287, 4),
    )
    info = _ebml_uint(0x2AD7B1, 1_000_000) + _ebml(0x4D80, b"tests")
    if stated_duration:
        info += _ebml(0x4489, struct.pack(">d", seconds * 1000))
    track = _ebml(
        0xAE,
        _ebml_uint(0xD7, 1)
        + _ebml_uint(0x73C5, 1)
        + _ebml_uint(0x83, 2)
        + _ebml(0x86, b"A_OPUS")
        + _ebml(0xE1, _ebml(0xB5, struct.pack(">f", 48000.0)) + _ebml_uint(0x9F, 1)),
    )
    clusters = b""
    frames = round(seconds * 1000 / frame_ms)
    per_cluster = 1000 // frame_ms  # one cluster a second, as recorders write them
    for first in range(0, frames, per_cluster):
        blocks = b"".join(
            _ebml(0xA3, b"\x81" + struct.pack(">h", (i - first) * frame_ms) + b"\x80" + b"\xf8\0")
            for i in range(first, min(frames, first + per_cluster))
        )
        clusters += _ebml(
            0x1F43B675, _ebml_uint(0xE7, first * frame_ms) + blocks, unknown_size=live
        )
    body = _ebml(0x1549A966, info) + _ebml(0x1654AE6B, track) + clusters
    return header + _ebml(0x18538067, body, unknown_size=live)
