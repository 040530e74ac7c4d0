"""Where the messages of chosen topics lie in an MCAP file: payload offsets, lengths and log times,
found through its chunks' message index records, for reading them as columns (cdr_columns.ColumnReader).
Uncompressed, indexed chunks only (what rosbags' and rosbag2's MCAP writers give by default); anything
else raises McapScanError, and the caller reads the bag message by message instead."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAGIC = b"\x89MCAP0\r\n"
_FOOTER, _CHANNEL, _MESSAGE, _CHUNK, _MESSAGE_INDEX = 0x02, 0x04, 0x05, 0x06, 0x07
_MESSAGE_PREFIX = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log time, publish time


class McapScanError(ValueError):
    """The file is not an MCAP file this scanner reads (compressed or unindexed chunks, a cut file)."""


@dataclass(frozen=True)
class Located:
    """A topic's messages in log-time order (ties in file order): payload start and length in the
    file's bytes, log time [ns]."""

    start: np.ndarray
    length: np.ndarray
    log_time: np.ndarray


def _u(data: memoryview, at: int, size: int) -> int:
    return int.from_bytes(data[at : at + size], "little")


def _string(data: memoryview, at: int) -> tuple[str, int]:
    n = _u(data, at, 4)
    return bytes(data[at + 4 : at + 4 + n]).decode(), at + 4 + n


def _holds_a_message(data: memoryview, start: int, end: int) -> bool:
    o = start
    while o + 9 <= end:
        if data[o] == _MESSAGE:
            return True
        o += 9 + _u(data, o + 1, 8)
    return False


def scan(path: Path, topics: set[str], mapped: bool = False) -> tuple[np.ndarray, dict[str, Located]]:
    """The file's bytes (read, or with `mapped` mapped from the file) and, for each of `topics` the file
    has, where its messages are."""
    buf = np.memmap(path, dtype=np.uint8, mode="r") if mapped else np.fromfile(path, dtype=np.uint8)
    data = memoryview(buf)
    size = len(buf)
    if bytes(data[:8]) != MAGIC:
        raise McapScanError(f"{path}: not an MCAP file")
    channels: dict[int, str] = {}
    found: dict[int, list[tuple[np.ndarray, np.ndarray, int]]] = {}
    chunk: tuple[int, int] | None = None  # the latest chunk's records [start, end) in the file
    indexed = True
    o, ended = 8, False
    while o + 9 <= size:
        op, n = data[o], _u(data, o + 1, 8)
        body, o = o + 9, o + 9 + n
        if o > size:
            raise McapScanError(f"{path}: cut inside a record")
        if op == _CHANNEL:
            channels[_u(data, body, 2)] = _string(data, body + 4)[0]
        elif op == _CHUNK:
            if chunk is not None and not indexed and _holds_a_message(data, *chunk):
                raise McapScanError(f"{path}: a chunk without message index")
            compression, at = _string(data, body + 28)
            if compression:
                raise McapScanError(f"{path}: compressed chunks ({compression})")
            chunk, indexed = (at + 8, at + 8 + _u(data, at, 8)), False
        elif op == _MESSAGE_INDEX:
            if chunk is None:
                raise McapScanError(f"{path}: a message index before any chunk")
            cid, count = _u(data, body, 2), _u(data, body + 2, 4) // 16
            pairs = np.frombuffer(buf, dtype="<u8", count=2 * count, offset=body + 6).reshape(count, 2)
            found.setdefault(cid, []).append((pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64), chunk))
            indexed = True
        elif op == _FOOTER:
            ended = True
            break
    if not ended:
        raise McapScanError(f"{path}: no footer (a cut file: reindex it)")
    if chunk is not None and not indexed and _holds_a_message(data, *chunk):
        raise McapScanError(f"{path}: a chunk without message index")
    unknown = set(found) - set(channels)
    if unknown:
        raise McapScanError(f"{path}: messages on undeclared channels {sorted(unknown)}")
    out = {}
    for cid, parts in found.items():
        if channels[cid] in topics:
            out[channels[cid]] = _locate(buf, parts, path)
    return buf, out


def _locate(buf: np.ndarray, parts: list[tuple[np.ndarray, np.ndarray, tuple[int, int]]], path: Path) -> Located:
    times, starts, lengths = [], [], []
    for t, off, (begin, end) in parts:
        at = begin + off
        if np.any(at < begin) or np.any(at + _MESSAGE_PREFIX > end) or np.any(buf[at] != _MESSAGE):
            raise McapScanError(f"{path}: a message index points outside its chunk's messages")
        reclen = buf[(at + 1)[:, None] + np.arange(8)].view("<u8")[:, 0].astype(np.int64)
        length = reclen - (_MESSAGE_PREFIX - 9)
        if np.any(length < 0) or np.any(at + 9 + reclen > end):
            raise McapScanError(f"{path}: a message runs past its chunk")
        times.append(t)
        starts.append(at + _MESSAGE_PREFIX)
        lengths.append(length)
    t, s, n = np.concatenate(times), np.concatenate(starts), np.concatenate(lengths)
    order = np.lexsort((s, t))
    return Located(s[order], n[order], t[order])


@dataclass(frozen=True)
class Timeline:
    """Messages of several topics in log-time order (ties in file order): topics[topic[i]] is message i's
    topic; its payload is buf[start[i] : start[i] + length[i]]."""

    buf: np.ndarray
    topics: list[str]
    topic: np.ndarray
    log_time: np.ndarray
    start: np.ndarray
    length: np.ndarray

    def header_stamps(self) -> np.ndarray:
        """[ns] of each message whose first field is a std_msgs/Header (the CDR byte order of each)."""
        raw = self.buf[(self.start + 4)[:, None] + np.arange(8)]
        little = (self.buf[self.start + 1] & 1).astype(bool)
        le = raw[:, :4].copy().view("<i4")[:, 0].astype(np.int64) * 1_000_000_000 + raw[:, 4:].copy().view("<u4")[:, 0]
        be = raw[:, :4].copy().view(">i4")[:, 0].astype(np.int64) * 1_000_000_000 + raw[:, 4:].copy().view(">u4")[:, 0]
        return np.where(little, le, be)


def timeline(path: Path, topics: list[str]) -> Timeline:
    """The messages of `topics` in one MCAP file, the file mapped (nothing read before it is needed)."""
    buf, located = scan(path, set(topics), mapped=True)
    names = [t for t in topics if t in located]
    if not names:
        empty = np.zeros(0, dtype=np.int64)
        return Timeline(buf, [], empty, empty, empty, empty)
    which = np.concatenate([np.full(len(located[t].start), i, dtype=np.int64) for i, t in enumerate(names)])
    log_time = np.concatenate([located[t].log_time for t in names])
    start = np.concatenate([located[t].start for t in names])
    length = np.concatenate([located[t].length for t in names])
    order = np.lexsort((start, log_time))
    return Timeline(buf, names, which[order], log_time[order], start[order], length[order])
