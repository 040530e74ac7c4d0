"""Where the messages of chosen topics lie in an MCAP file: payload offsets, lengths and log times,
found through its chunks' message index records, for reading them as columns (cdr_columns.ColumnReader).
Indexed chunks only (what rosbags', rosbag2's and our writers give), uncompressed or compressed with zstd
or lz4: the payloads are found in the file's own bytes if every chunk holding a chosen topic is
uncompressed, else in one buffer of those chunks' records, decompressed before anything is read. Anything
else raises McapScanError, and the caller reads the bag message by message instead."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

MAGIC = b"\x89MCAP0\r\n"
_FOOTER, _CHANNEL, _MESSAGE, _CHUNK, _MESSAGE_INDEX = 0x02, 0x04, 0x05, 0x06, 0x07
_MESSAGE_PREFIX = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log time, publish time


class McapScanError(ValueError):
    """The file is not an MCAP file this scanner reads (unindexed chunks, an unknown compression, a cut
    file)."""


@dataclass(frozen=True)
class Located:
    """A topic's messages in log-time order (ties in file order): payload start and length in the
    bytes scan() returns, log time [ns]."""

    start: np.ndarray
    length: np.ndarray
    log_time: np.ndarray


@dataclass(frozen=True)
class _Chunk:
    """A chunk record: its records are file[start : start + size], compressed with `compression` ("" for
    none) from `records` bytes."""

    compression: str
    start: int
    size: int
    records: int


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


def _decompress(data: memoryview, chunk: _Chunk, path: Path) -> bytes:
    """The records of a compressed chunk."""
    if chunk.compression not in ("zstd", "lz4"):
        raise McapScanError(f"{path}: chunks compressed with {chunk.compression!r}, which this scanner cannot read")
    raw = data[chunk.start : chunk.start + chunk.size]
    try:
        if chunk.compression == "zstd":
            import zstandard

            out = zstandard.ZstdDecompressor().decompress(raw, max_output_size=chunk.records)
        else:
            import lz4.frame

            out = lz4.frame.decompress(raw)
    except (ValueError, RuntimeError) as err:  # zstandard.ZstdError is a ValueError, lz4's a RuntimeError
        raise McapScanError(f"{path}: a {chunk.compression} chunk that does not decompress ({err})") from None
    if len(out) != chunk.records:
        raise McapScanError(f"{path}: a {chunk.compression} chunk of {len(out)} bytes, its record says {chunk.records}")
    return out


def _unindexed_holds_a_message(data: memoryview, chunk: _Chunk, path: Path) -> bool:
    if not chunk.compression:
        return _holds_a_message(data, chunk.start, chunk.start + chunk.size)
    records = _decompress(data, chunk, path)
    return _holds_a_message(memoryview(records), 0, len(records))


def scan(path: Path, topics: set[str], mapped: bool = False) -> tuple[np.ndarray, dict[str, Located]]:
    """The bytes the payloads lie in (the file's, read or with `mapped` mapped from it; or the chosen
    topics' chunks decompressed) and, for each of `topics` the file has, where its messages are."""
    buf = np.memmap(path, dtype=np.uint8, mode="r") if mapped else np.fromfile(path, dtype=np.uint8)
    data = memoryview(buf)
    size = len(buf)
    if bytes(data[:8]) != MAGIC:
        raise McapScanError(f"{path}: not an MCAP file")
    channels: dict[int, str] = {}
    found: dict[int, list[tuple[np.ndarray, np.ndarray, int]]] = {}  # per channel: times, offsets, chunk
    chunks: list[_Chunk] = []
    indexed = True  # the latest chunk has a message index
    o, ended = 8, False
    while o + 9 <= size:
        op, n = data[o], _u(data, o + 1, 8)
        body, o = o + 9, o + 9 + n
        if o > size:
            raise McapScanError(f"{path}: cut inside a record")
        if op == _CHANNEL:
            channels[_u(data, body, 2)] = _string(data, body + 4)[0]
        elif op == _CHUNK:
            if chunks and not indexed and _unindexed_holds_a_message(data, chunks[-1], path):
                raise McapScanError(f"{path}: a chunk without message index")
            compression, at = _string(data, body + 28)
            chunks.append(_Chunk(compression, at + 8, _u(data, at, 8), _u(data, body + 16, 8)))
            if at + 8 + chunks[-1].size > o:
                raise McapScanError(f"{path}: a chunk's records run past its record")
            indexed = False
        elif op == _MESSAGE_INDEX:
            if not chunks:
                raise McapScanError(f"{path}: a message index before any chunk")
            cid, count = _u(data, body, 2), _u(data, body + 2, 4) // 16
            pairs = np.frombuffer(buf, dtype="<u8", count=2 * count, offset=body + 6).reshape(count, 2)
            found.setdefault(cid, []).append(
                (pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64), len(chunks) - 1)
            )
            indexed = True
        elif op == _FOOTER:
            ended = True
            break
    if not ended:
        raise McapScanError(f"{path}: no footer (a cut file: reindex it)")
    if chunks and not indexed and _unindexed_holds_a_message(data, chunks[-1], path):
        raise McapScanError(f"{path}: a chunk without message index")
    unknown = set(found) - set(channels)
    if unknown:
        raise McapScanError(f"{path}: messages on undeclared channels {sorted(unknown)}")
    wanted = [cid for cid in found if channels[cid] in topics]
    used = sorted({k for cid in wanted for _, _, k in found[cid]})
    if any(chunks[k].compression for k in used):
        buf, ranges = _records_of(data, chunks, used, path)
    else:
        ranges = {k: (chunks[k].start, chunks[k].start + chunks[k].size) for k in used}
    out = {}
    for cid in wanted:
        parts = [(t, off, ranges[k]) for t, off, k in found[cid]]
        out[channels[cid]] = _locate(buf, parts, path)
    return buf, out


def _records_of(
    data: memoryview, chunks: list[_Chunk], used: list[int], path: Path
) -> tuple[np.ndarray, dict[int, tuple[int, int]]]:
    """One buffer of the records of chunks[used] (decompressed), and where each chunk's records lie in it."""
    out = np.empty(sum(chunks[k].records if chunks[k].compression else chunks[k].size for k in used), np.uint8)
    ranges, at = {}, 0
    for k in used:
        c = chunks[k]
        raw = _decompress(data, c, path) if c.compression else data[c.start : c.start + c.size]
        out[at : at + len(raw)] = np.frombuffer(raw, dtype=np.uint8)
        ranges[k] = (at, at + len(raw))
        at += len(raw)
    return out, ranges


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
    """The messages of `topics` in one MCAP file, the file mapped (nothing read before it is needed) or,
    where their chunks are compressed, those chunks decompressed at once."""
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
