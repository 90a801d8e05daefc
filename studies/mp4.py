"""Read the duration of a fragmented MP4 (as browsers record it) from its movie fragments."""

import struct

# Boxes whose children are read; every other box is skipped by its size.
_CONTAINERS = {b"moov", b"trak", b"mdia", b"mvex", b"moof", b"traf"}


class Mp4Error(ValueError):
    """The fragments of the MP4 file cannot be read; the message says why."""


def _boxes(data: bytes, start: int, end: int):
    """Yield (type, payload start, payload end) of the boxes in data[start:end], in order."""
    at = start
    while at + 8 <= end:
        size, kind = struct.unpack(">I4s", data[at : at + 8])
        header = 8
        if size == 1:
            if at + 16 > end:
                raise Mp4Error("the file ends inside a box header")
            (size,) = struct.unpack(">Q", data[at + 8 : at + 16])
            header = 16
        elif size == 0:
            size = end - at
        if size < header:
            raise Mp4Error(f"a malformed box at byte {at}")
        # A recording cut short keeps the fragments before the cut.
        yield kind, at + header, min(at + size, end)
        at += size


def fragmented_mp4_duration(data: bytes) -> float | None:
    """Return the seconds the movie fragments of data span, or None if it has no fragments.

    Browsers' MediaRecorder writes an empty moov whose stated duration is (nearly) zero and
    puts every sample in moof fragments; mutagen reads only the stated duration.
    """
    timescales: dict[int, int] = {}
    default_durations: dict[int, int] = {}
    ends: list[float] = []
    fragmented = False

    def walk(start: int, end: int, track: int | None, state: dict) -> None:
        nonlocal fragmented
        for kind, body, stop in _boxes(data, start, end):
            payload = data[body:stop]
            if kind == b"trak":
                walk(body, stop, None, {})
            elif kind == b"traf":
                fragmented = True
                _fragment(data, body, stop, timescales, default_durations, ends)
            elif kind in _CONTAINERS:
                walk(body, stop, track, state)
            elif kind == b"tkhd" and len(payload) >= 24:
                offset = 20 if payload[0] == 1 else 12
                state["track"] = struct.unpack(">I", payload[offset : offset + 4])[0]
            elif kind == b"mdhd" and len(payload) >= 24:
                offset = 20 if payload[0] == 1 else 12
                timescale = struct.unpack(">I", payload[offset : offset + 4])[0]
                if "track" in state:
                    timescales[state["track"]] = timescale
            elif kind == b"trex" and len(payload) >= 16:
                track_id, _, duration = struct.unpack(">III", payload[4:16])
                default_durations[track_id] = duration

    walk(0, len(data), None, {})
    if not fragmented:
        return None
    if not ends:
        raise Mp4Error("the MP4 file's fragments hold no timed samples")
    return max(ends)


def _fragment(data, start, end, timescales, default_durations, ends) -> None:
    """Add the end time (seconds) of one track fragment to ends."""
    track = base = None
    default = None
    runs: list[bytes] = []
    for kind, body, stop in _boxes(data, start, end):
        payload = data[body:stop]
        if kind == b"tfhd" and len(payload) >= 8:
            flags = int.from_bytes(payload[1:4], "big")
            track = struct.unpack(">I", payload[4:8])[0]
            at = 8 + (8 if flags & 0x01 else 0) + (4 if flags & 0x02 else 0)
            if flags & 0x08 and len(payload) >= at + 4:
                default = struct.unpack(">I", payload[at : at + 4])[0]
        elif kind == b"tfdt" and len(payload) >= 8:
            base = (
                struct.unpack(">Q", payload[4:12])[0]
                if payload[0] == 1
                else struct.unpack(">I", payload[4:8])[0]
            )
        elif kind == b"trun":
            runs.append(payload)
    timescale = timescales.get(track)
    if not timescale or base is None:
        raise Mp4Error("a movie fragment names no track timescale or start time")
    if default is None:
        default = default_durations.get(track, 0)
    total = 0
    for run in runs:
        total += _run_duration(run, default)
    ends.append((base + total) / timescale)


def _run_duration(run: bytes, default: int) -> int:
    if len(run) < 8:
        raise Mp4Error("a track run too short to hold its sample count")
    flags = int.from_bytes(run[1:4], "big")
    (count,) = struct.unpack(">I", run[4:8])
    if not flags & 0x100:
        return count * default
    at = 8 + (4 if flags & 0x01 else 0) + (4 if flags & 0x04 else 0)
    per_sample = 4 * bin(flags & 0xF00).count("1")
    if at + count * per_sample > len(run):
        raise Mp4Error("a track run ends before its samples")
    return sum(
        struct.unpack(">I", run[at + i * per_sample : at + i * per_sample + 4])[0]
        for i in range(count)
    )
