"""A rosbags MCAP bag Writer that also takes many messages at once: `write_steps` lays out a block of
steps (one message per topic per step, all of a topic's messages of one length) as MCAP message records
with numpy, a chunk at a time. Everything else (schemas, channels, the summary, metadata.yaml) is rosbags'
own Writer, so a bag written this way has the same metadata as one written message by message, and its
chunks are compressed as JazzyWriter's (zstd by default)."""

from __future__ import annotations

from collections.abc import Sequence
from io import BytesIO
from pathlib import Path

import numpy as np
from rosbags.interfaces import Connection
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import McapWriter, write_record, write_string, write_uint32, write_uint64

from .bag_writer import DEFAULT_COMPRESSION, JazzyWriter

CHUNK_BYTES = 1 << 20  # uncompressed chunk size, as rosbags' writer closes its chunks
_MESSAGE = 0x05
_RECORD_PREFIX = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log time, publish time


class _IndexedChunk:
    """Per channel of the pending chunk: log times and offsets (numpy arrays, in order)."""

    def __init__(self) -> None:
        self.index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}

    def add(self, cid: int, times: np.ndarray, offsets: np.ndarray) -> None:
        self.index.setdefault(cid, []).append((times, offsets))

    def records(self, cid: int) -> bytes:
        times = np.concatenate([t for t, _ in self.index[cid]])
        offsets = np.concatenate([o for _, o in self.index[cid]])
        pairs = np.empty((len(times), 2), dtype="<u8")
        pairs[:, 0], pairs[:, 1] = times, offsets
        return pairs.tobytes()


class _BulkMcap(McapWriter):
    """rosbags' McapWriter whose pending chunk may also hold blocks laid out by `write_block`."""

    def __init__(self, path: Path, compression: object) -> None:
        super().__init__(path, compression)  # type: ignore[arg-type]
        self.bulk = _IndexedChunk()

    def write_block(self, records: np.ndarray, cids: Sequence[int], times: np.ndarray, cols: Sequence[int],
                    stride: int) -> None:  # fmt: skip
        """Append `records` (steps x stride bytes) to the pending chunk: step k's message for channel
        cids[i] starts at column cols[i] and is stamped times[k]."""
        if self.chunk.msgs:
            raise RuntimeError("write_block after write() in the same chunk")
        base = self.chunk.bio.tell()
        self.chunk.bio.write(records.tobytes())
        steps = len(times)
        start, end = int(times.min()), int(times.max())
        self.chunk.message_start_time = min(start, self.chunk.message_start_time)
        self.chunk.message_end_time = max(end, self.chunk.message_end_time)
        self.message_start_time = min(start, self.message_start_time)
        self.message_end_time = max(end, self.message_end_time)
        row = base + stride * np.arange(steps, dtype=np.uint64)
        for cid, col in zip(cids, cols, strict=True):
            self.channel_stats[cid] += steps
            self.bulk.add(cid, times.astype(np.uint64), row + np.uint64(col))

    def close_chunk(self) -> None:
        """rosbags' close_chunk with the block indexes written by numpy (same records)."""
        if not self.bulk.index:
            super().close_chunk()
            return
        chunk, bio = self.chunk, self.bio
        raw = chunk.bio.getvalue()
        rec = BytesIO()
        write_uint64(rec, chunk.message_start_time)
        write_uint64(rec, chunk.message_end_time)
        write_uint64(rec, len(raw))
        write_uint32(rec, 0)
        compressed = self.compressor(raw)
        write_string(rec, self.compression)
        write_uint64(rec, len(compressed))
        rec.write(compressed)
        chunk_start = bio.tell()
        write_record(bio, 0x06, rec)
        chunk_end = bio.tell()
        offsets = []
        for cid in sorted(self.bulk.index):
            offsets.append((cid, bio.tell()))
            pairs = self.bulk.records(cid)
            rec = BytesIO()
            rec.write(cid.to_bytes(2, "little"))
            write_uint32(rec, len(pairs))
            rec.write(pairs)
            write_record(bio, 0x07, rec)
        rec = BytesIO()
        write_uint64(rec, chunk.message_start_time)
        write_uint64(rec, chunk.message_end_time)
        write_uint64(rec, chunk_start)
        write_uint64(rec, chunk_end - chunk_start)
        write_uint32(rec, len(offsets) * 10)
        for cid, offset in offsets:
            rec.write(cid.to_bytes(2, "little"))
            write_uint64(rec, offset)
        write_uint64(rec, bio.tell() - chunk_end)
        write_string(rec, self.compression)
        write_uint64(rec, len(compressed))
        write_uint64(rec, len(raw))
        self.chunks.append(rec)
        self.chunk = type(chunk)(2**63 - 1, 0, BytesIO(), type(chunk.msgs)(list))
        self.bulk = _IndexedChunk()


class BulkWriter(JazzyWriter):
    """rosbags' Writer (MCAP, as JazzyWriter) plus `write_steps`."""

    STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: _BulkMcap}

    def __init__(self, path: Path, compression: str = DEFAULT_COMPRESSION) -> None:
        super().__init__(path, version=9, storage_plugin=StoragePlugin.MCAP, compression=compression)

    def write_steps(self, conns: Sequence[Connection], times: np.ndarray, payloads: Sequence[np.ndarray]) -> None:
        """Step k writes payloads[i][k] on conns[i], in that order, all stamped times[k] [ns]; each
        payloads[i] is an (steps, L_i) uint8 array."""
        storage = self.storage
        assert isinstance(storage, _BulkMcap), "open the writer first"
        steps = len(times)
        times = np.asarray(times, dtype=np.int64)
        stamps = times.astype("<u8").view(np.uint8).reshape(steps, 8)
        blocks, cols, col = [], [], 0
        for conn, data in zip(conns, payloads, strict=True):
            prefix = np.zeros(_RECORD_PREFIX - 16, dtype=np.uint8)
            prefix[0] = _MESSAGE
            prefix[1:9] = np.frombuffer((_RECORD_PREFIX - 9 + data.shape[1]).to_bytes(8, "little"), np.uint8)
            prefix[9:11] = np.frombuffer(conn.id.to_bytes(2, "little"), np.uint8)
            blocks += [np.broadcast_to(prefix, (steps, len(prefix))), stamps, stamps, data]
            cols.append(col)
            col += _RECORD_PREFIX + data.shape[1]
            self.counts[conn.id] += steps
        if steps == 0:
            return
        self.min_timestamp = min(int(times.min()), self.min_timestamp)
        self.max_timestamp = max(int(times.max()), self.max_timestamp)
        records = np.concatenate(blocks, axis=1)
        per_chunk = max(1, CHUNK_BYTES // col)
        cids = [c.id for c in conns]
        for k in range(0, steps, per_chunk):
            sl = slice(k, k + per_chunk)
            storage.write_block(records[sl], cids, times[sl], cols, col)
            storage.close_chunk()
