"""Read the duration of a WebM (Matroska) audio file from its EBML elements, without decoding it."""

import math
import struct
from dataclasses import dataclass, field
from itertools import pairwise
from statistics import median

EBML_MAGIC = b"\x1a\x45\xdf\xa3"

_EBML = 0x1A45DFA3
_DOC_TYPE = 0x4282
_SEGMENT = 0x18538067
_INFO = 0x1549A966
_TIMECODE_SCALE = 0x2AD7B1
_DURATION = 0x4489
_TRACKS = 0x1654AE6B
_TRACK_ENTRY = 0xAE
_TRACK_NUMBER = 0xD7
_TRACK_TYPE = 0x83
_CLUSTER = 0x1F43B675
_CLUSTER_TIMECODE = 0xE7
_SIMPLE_BLOCK = 0xA3
_BLOCK_GROUP = 0xA0
_BLOCK = 0xA1
_BLOCK_DURATION = 0x9B
_AUDIO_TRACK = 2
_INT16 = struct.Struct(">h")
# Elements whose children are read in place; every other element is skipped by its size. Reading
# children in place also copes with the "unknown size" that live recorders write for the
# Segment and each Cluster, since they cannot know it while recording.
_CONTAINERS = {_EBML, _SEGMENT, _INFO, _TRACKS, _TRACK_ENTRY, _CLUSTER, _BLOCK_GROUP}
_DOC_TYPES = {b"webm", b"matroska"}


class WebmError(ValueError):
    """The bytes are not a WebM audio file whose duration can be read; the message says why."""


class _Truncated(WebmError):
    """The bytes end inside an element header."""


@dataclass
class _Scan:
    doc_type: bytes = b""
    scale_ns: int = 1_000_000
    duration: float | None = None
    audio_tracks: set[int] = field(default_factory=set)
    track_number: int | None = None
    track_type: int | None = None
    cluster_time: int | None = None
    # Per track: the start of every block, and the end of blocks that state their duration.
    starts: dict[int, list[int]] = field(default_factory=dict)
    ends: list[int] = field(default_factory=list)
    last_block: tuple[int, int] | None = None  # (track, start) of the latest Block


def _vint(data: bytes, at: int, *, keep_marker: bool) -> tuple[int, int, bool]:
    """Return (value, length, all_ones) of the EBML variable-size integer at offset at."""
    if at >= len(data):
        raise _Truncated("the file ends inside an element")
    first = data[at]
    if first == 0:
        raise WebmError(f"a malformed element header at byte {at}")
    length = 8 - first.bit_length() + 1
    if at + length > len(data):
        raise _Truncated("the file ends inside an element")
    value = first if keep_marker else first & (0xFF >> length)
    for byte in data[at + 1 : at + length]:
        value = (value << 8) | byte
    all_ones = not keep_marker and value == (1 << (7 * length)) - 1
    return value, length, all_ones


def _uint(payload: bytes) -> int:
    return int.from_bytes(payload, "big") if payload else 0


def webm_duration(data: bytes) -> float:
    """Return the duration in seconds of a WebM file with an audio track, or raise WebmError.

    The Segment's Duration is used when the file states one; otherwise (as in Chromium's
    MediaRecorder output) the end of the last block, from the cluster and block timestamps.
    """
    if not data.startswith(EBML_MAGIC):
        raise WebmError("the file's content is not WebM (no EBML header)")
    scan = _Scan()
    at = 0
    while at < len(data):
        try:
            element, id_length, _ = _vint(data, at, keep_marker=True)
            size, size_length, unknown = _vint(data, at + id_length, keep_marker=False)
        except _Truncated:
            break  # a recording cut short keeps the blocks before the cut
        body = at + id_length + size_length
        if element in _CONTAINERS:
            _enter(scan, element)
            at = body
            continue
        if unknown:
            raise WebmError(f"an element of unknown size at byte {at}")
        if body + size > len(data):
            break  # a recording cut short keeps the blocks before the cut
        if element in (_SIMPLE_BLOCK, _BLOCK):
            # The commonest element by far: read its timestamp in place, without a copy.
            _block(scan, data, body, size)
        else:
            _read(scan, element, data[body : body + size])
        at = body + size
    _leave_track(scan)
    return _seconds(scan)


def _enter(scan: _Scan, element: int) -> None:
    if element == _TRACK_ENTRY:
        _leave_track(scan)
    if element == _CLUSTER:
        _leave_track(scan)
        scan.cluster_time = None


def _leave_track(scan: _Scan) -> None:
    if scan.track_number is not None and scan.track_type == _AUDIO_TRACK:
        scan.audio_tracks.add(scan.track_number)
    scan.track_number = scan.track_type = None


def _read(scan: _Scan, element: int, payload: bytes) -> None:
    if element == _DOC_TYPE:
        scan.doc_type = payload.rstrip(b"\0")
    elif element == _TIMECODE_SCALE:
        scan.scale_ns = _uint(payload) or 1_000_000
    elif element == _DURATION and len(payload) in (4, 8):
        scan.duration = struct.unpack(">f" if len(payload) == 4 else ">d", payload)[0]
    elif element == _TRACK_NUMBER:
        scan.track_number = _uint(payload)
    elif element == _TRACK_TYPE:
        scan.track_type = _uint(payload)
    elif element == _CLUSTER_TIMECODE:
        scan.cluster_time = _uint(payload)
    elif element == _BLOCK_DURATION and scan.last_block is not None:
        scan.ends.append(scan.last_block[1] + _uint(payload))


def _block(scan: _Scan, data: bytes, body: int, size: int) -> None:
    if scan.cluster_time is None:
        return
    track, length, _ = _vint(data, body, keep_marker=False)
    if size < length + 2:
        raise WebmError("a block too short to hold its timestamp")
    (relative,) = _INT16.unpack_from(data, body + length)
    start = scan.cluster_time + relative
    starts = scan.starts.get(track)
    if starts is None:
        starts = scan.starts[track] = []
    starts.append(start)
    scan.last_block = (track, start)


def _seconds(scan: _Scan) -> float:
    if scan.doc_type not in _DOC_TYPES:
        raise WebmError("the file is EBML but not WebM or Matroska")
    if not scan.audio_tracks:
        raise WebmError("the WebM file has no audio track")
    if scan.duration is not None and math.isfinite(scan.duration) and scan.duration > 0:
        return scan.duration * scan.scale_ns / 1e9
    ends = list(scan.ends)
    for track in scan.audio_tracks:
        starts = sorted(scan.starts.get(track, []))
        if not starts:
            continue
        # A SimpleBlock states no duration: the last one lasts as long as the typical step.
        steps = [b - a for a, b in pairwise(starts) if b > a]
        ends.append(starts[-1] + (median(steps) if steps else 0))
    end = max(ends, default=0)
    if end <= 0:
        raise WebmError("the WebM file holds no timed audio blocks")
    return end * scan.scale_ns / 1e9
