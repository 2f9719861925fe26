# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""Whether a task's outputs are already on disk, whole, and made by the task
as it stands now (its fingerprint in their headers), so that a re-run does
only what is missing."""

import os
import struct

from gkshot.graph import FINGERPRINT_ATTRIBUTE, Task

_EXR_MAGIC = b"\x76\x2f\x31\x01"
_TILED, _DEEP, _MULTIPART = 0x200, 0x800, 0x1000
# Scanlines per chunk by OpenEXR compression number: none, rle, zips, zip,
# piz, pxr24, b44, b44a, dwaa, dwab.
_LINES_PER_CHUNK = {0: 1, 1: 1, 2: 1, 3: 16, 4: 32, 5: 16, 6: 32, 7: 32, 8: 32, 9: 256}
_FIRST_READ = 64 << 10  # most headers fit; a larger one is read again whole
_MOST_HEADER = 16 << 20


class _Truncated(Exception):
    pass


def _read_cstring(data: bytes, at: int) -> tuple[str, int]:
    end = data.find(b"\0", at)
    if end < 0:
        raise _Truncated
    return data[at:end].decode("latin-1"), end + 1


def exr_header(path: str) -> dict[str, bytes] | None:
    """The attributes of an EXR's first header, raw, or None where the file
    is not a whole OpenEXR file (a single-part scanline file's last chunk
    must lie inside it)."""
    try:
        with open(path, "rb") as f:
            data = f.read(_FIRST_READ)
            size = os.fstat(f.fileno()).st_size
            parsed = _parse_header(data)
            if parsed is None and len(data) == _FIRST_READ:
                f.seek(0)
                data = f.read(_MOST_HEADER)
                parsed = _parse_header(data)
    except OSError:
        return None
    if parsed is None:
        return None
    flags, attributes, at = parsed
    if flags & (_TILED | _DEEP | _MULTIPART):
        return attributes  # only the header is checked
    try:
        whole = _scanline_chunks_whole(path, at, size, attributes)
    except (OSError, ValueError, struct.error):
        whole = False
    return attributes if whole else None


def _parse_header(data: bytes):
    """(version flags, attributes, offset after the header), or None."""
    if data[:4] != _EXR_MAGIC or len(data) < 8:
        return None
    flags = struct.unpack_from("<I", data, 4)[0]
    attributes: dict[str, bytes] = {}
    at = 8
    try:
        while True:
            name, at = _read_cstring(data, at)
            if not name:
                return flags, attributes, at
            _, at = _read_cstring(data, at)
            (length,) = struct.unpack_from("<i", data, at)
            if length < 0 or at + 4 + length > len(data):
                return None
            attributes[name] = data[at + 4:at + 4 + length]
            at += 4 + length
    except (_Truncated, struct.error):
        return None


def _scanline_chunks_whole(path, at, size, attributes) -> bool:
    try:
        _, ymin, _, ymax = struct.unpack("<4i", attributes["dataWindow"])
        lines = _LINES_PER_CHUNK[attributes["compression"][0]]
    except (KeyError, struct.error, IndexError):
        return False
    chunks = (ymax - ymin + lines) // lines
    if chunks < 1:
        return False
    table_end = at + 8 * chunks
    if table_end > size:
        return False
    with open(path, "rb") as f:
        f.seek(at)
        offsets = struct.unpack(f"<{chunks}Q", f.read(8 * chunks))
        last = max(offsets)
        if min(offsets) < table_end or last + 8 > size:
            return False
        f.seek(last)
        _, length = struct.unpack("<2i", f.read(8))
    return last + 8 + length <= size


def _exr_fingerprint(path: str) -> str | None:
    header = exr_header(path)
    if header is None or FINGERPRINT_ATTRIBUTE not in header:
        return None
    if "gkrender:spp_requested" in header:
        return None  # a render stopped early (Ctrl-C) holds fewer samples
    # A string attribute is its bytes, with no terminator.
    return header[FINGERPRINT_ATTRIBUTE].decode("utf-8", "replace")


def _half_fingerprint(path: str) -> str | None:
    """A half render's fingerprint, where its size is what its header says."""
    try:
        with open(path, "rb") as f:
            if f.read(8) != b"GKHALF01":
                return None
            (length,) = struct.unpack("<I", f.read(4))
            text = f.read(length).decode("utf-8", "replace")
            size = os.fstat(f.fileno()).st_size
    except (OSError, struct.error):
        return None
    fields = dict(line.split("=", 1) for line in text.splitlines() if "=" in line)
    try:
        pixels = int(fields["width"]) * int(fields["height"])
        whole = size == 12 + length + pixels * int(fields["record_bytes"])
    except (KeyError, ValueError):
        return None
    return fields.get("attribute." + FINGERPRINT_ATTRIBUTE) if whole else None


def output_fingerprint(path: str) -> str | None:
    """The fingerprint a whole output carries, else None."""
    if path.endswith(".gkhalf"):
        return _half_fingerprint(path)
    return _exr_fingerprint(path)


def is_current(task: Task) -> bool:
    """Every output exists, is whole and carries the task's fingerprint."""
    return all(output_fingerprint(path) == task.fingerprint for path in task.outputs)


def tasks_to_run(tasks: dict[str, Task]) -> list[str]:
    """The tasks a run must do, dependencies first: a task runs where its
    outputs are not current or a dependency runs; a half render runs only
    where the join that reads it runs and it is not current."""
    current = {key: is_current(task) for key, task in tasks.items()}
    runs: dict[str, bool] = {}
    for key, task in tasks.items():  # dependencies come first
        if not task.intermediate:
            runs[key] = not current[key] or any(
                runs[d] for d in task.deps if not tasks[d].intermediate)
    for key, task in tasks.items():
        if runs.get(key):
            for d in task.deps:
                if tasks[d].intermediate and not current[d]:
                    runs[d] = True
    return [key for key in tasks if runs.get(key)]
