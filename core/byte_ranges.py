"""One byte range of an HTTP Range header (RFC 9110 §14), for serving stored media in parts."""

from __future__ import annotations

import re

# One range only: browsers ask for one to seek or to start playing (Safari asks for
# bytes=0-1 first and plays nothing without a 206); a list of ranges is answered whole.
_RANGE = re.compile(r"bytes=(\d*)-(\d*)")


class Unsatisfiable(ValueError):
    """The range lies wholly past the end of the file: answered 416."""


def byte_range(header: str | None, size: int) -> tuple[int, int] | None:
    """Return the (first, last) byte that header asks of a file of size bytes, or None for all.

    None when there is no header, or one this does not serve in part (another unit, several
    ranges, a malformed one): the whole file is then the answer, as RFC 9110 allows.
    """
    match = _RANGE.fullmatch((header or "").strip())
    if match is None or match.groups() == ("", ""):
        return None
    first, last = match.groups()
    if first == "":  # a suffix: the last N bytes
        length = int(last)
        if length == 0:
            raise Unsatisfiable("an empty suffix")
        return max(size - length, 0), size - 1
    start = int(first)
    end = size - 1 if last == "" else min(int(last), size - 1)
    if last != "" and int(last) < start:
        return None  # invalid: ignored, so the whole file
    if start >= size:
        raise Unsatisfiable(f"byte {start} of {size}")
    return start, end
