# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Frame ranges and wildcards with gkrender's and gkdenoise's meaning.

'#' alone is four digits; a run of two or more '#' is one digit each (as
Blender writes frame names); each '@' is one digit (src/common/frames.h).
"""

import re

_WILDCARD = re.compile(r"#+|@+")
MOST_FRAMES = 1_000_000


def has_wildcard(pattern: str) -> bool:
    return bool(_WILDCARD.search(pattern))


def substitute(pattern: str, frame: int) -> str:
    """`pattern` with its wildcard replaced by `frame`."""

    def digits(match: re.Match) -> str:
        run = match.group(0)
        width = 4 if run == "#" else len(run)
        return f"{frame:0{width}d}"

    return _WILDCARD.sub(digits, pattern, count=1)


def parse_frames(text: str) -> list[int]:
    """The frames of "1-48", "1-48x2", "3,5,7"; ValueError says what is wrong."""
    frames: list[int] = []
    for part in str(text).split(","):
        match = re.fullmatch(r"\s*(-?\d+)(?:-(-?\d+)(?:x(\d+))?)?\s*", part)
        if not match:
            raise ValueError(f"'{part}' is not a frame, a range (1-48) or a stepped "
                             "range (1-48x2)")
        first = int(match.group(1))
        last = int(match.group(2)) if match.group(2) else first
        step = int(match.group(3)) if match.group(3) else 1
        if last < first or step < 1:
            raise ValueError(f"'{part}' runs backwards or has a step below 1")
        if len(frames) + (last - first) // step + 1 > MOST_FRAMES:
            raise ValueError(f"more than {MOST_FRAMES} frames")
        frames.extend(range(first, last + 1, step))
    if len(set(frames)) != len(frames):
        raise ValueError("a frame is named twice")
    return frames


def range_text(frames: list[int]) -> str:
    """The shortest --frames text for `frames` (sorted, no duplicates)."""
    parts: list[str] = []
    start = 0
    while start < len(frames):
        end = start
        while end + 1 < len(frames) and frames[end + 1] == frames[end] + 1:
            end += 1
        parts.append(str(frames[start]) if end == start
                     else f"{frames[start]}-{frames[end]}")
        start = end + 1
    return ",".join(parts)
