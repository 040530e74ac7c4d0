"""Bags read a column at a time (mcap_scan + cdr_columns) give the same Trace as read message by message
with rosbags, their MCAP chunks compressed (zstd, lz4) or not; bags the columns cannot read (SQLite, an
unknown chunk compression) are read message by message or refused by the scan."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from spfp_bags.bag_read import read_trace, single_mcap_file
from spfp_bags.bag_write import write_bag
from spfp_bags.cdr_columns import ColumnError, ColumnReader
from spfp_bags.mcap_scan import McapScanError, scan
from trace_compare import assert_traces_equal

from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import default_scenario_path, load_scenario


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    """1 s of the paper scenario with a switch at 0.5 s."""
    sc = load_scenario(default_scenario_path()).with_options(duration=1.0, schedule=((0.0, "line"), (0.5, "circle")))
    out = tmp_path_factory.mktemp("read") / "bag"
    write_bag(EmbeddedRun(sc).run(), out, default_scenario_path().read_text())
    return out


def _copy(src: Path, out: Path, storage: StoragePlugin, compressed: bool) -> Path:
    """`src` copied message by message by rosbags' own Writer; `compressed`: its MCAP chunk compression
    (zstd at rosbags' level)."""
    w = Writer(out, version=9, storage_plugin=storage)
    if compressed:
        w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with AnyReader([src]) as r, w:
        conns = {
            c.id: w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest) for c in r.connections
        }
        for conn, t, raw in r.messages():
            w.write(conns[conn.id], t, raw)
    return out


def _chunk_compressions(mcap: Path) -> set[str]:
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    with mcap.open("rb") as f:
        return {r.compression for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)}


def test_columns_and_messages_give_the_same_trace(bag):
    assert _chunk_compressions(bag / "bag.mcap") == {"zstd"}  # write_bag's
    fast, slow = read_trace(bag), read_trace(bag, columns=False)
    assert_traces_equal(fast, slow)
    assert set(fast.status_constraint) == {"line", "circle"}
    assert len(fast.odom_t) == 1001


@pytest.mark.parametrize("how", ["rosbags-none", "rosbags-zstd", "ours-lz4", "ours-none"])
def test_columns_read_chunks_compressed_or_not(bag, tmp_path, how):
    writer, compression = how.split("-")
    out = tmp_path / "bag"
    if writer == "rosbags":
        _copy(bag, out, StoragePlugin.MCAP, compression == "zstd")
    else:
        sc = load_scenario(default_scenario_path()).with_options(
            duration=1.0, schedule=((0.0, "line"), (0.5, "circle"))
        )
        write_bag(EmbeddedRun(sc).run(), out, default_scenario_path().read_text(), compression=compression)
    mcap = next(out.glob("*.mcap"))
    assert _chunk_compressions(mcap) == {"" if compression == "none" else compression}
    _, located = scan(mcap, {"/clock", "/sync/status"})
    assert sorted(located) == ["/clock", "/sync/status"] and len(located["/clock"].start) == 1001
    fast = read_trace(out)
    assert_traces_equal(fast, read_trace(out, columns=False))
    assert_traces_equal(fast, read_trace(bag))


def test_a_sqlite_bag_is_read_message_by_message(bag, tmp_path):
    other = _copy(bag, tmp_path / "bag", StoragePlugin.SQLITE3, False)
    with pytest.raises(McapScanError, match="not a single MCAP file"):
        single_mcap_file(other)
    assert_traces_equal(read_trace(other), read_trace(bag))


def test_a_chunk_compression_the_scan_does_not_know_is_refused(bag, tmp_path):
    data = (bag / "bag.mcap").read_bytes()
    field = (4).to_bytes(4, "little") + b"zstd"  # the chunk records' (and chunk indexes') compression field
    assert data.count(field) >= 2
    odd = tmp_path / "odd.mcap"
    odd.write_bytes(data.replace(field, (4).to_bytes(4, "little") + b"brot"))
    with pytest.raises(McapScanError, match="compressed with 'brot'"):
        scan(odd, {"/clock"})


def test_a_cut_file_is_refused_by_the_scan(bag, tmp_path):
    cut = tmp_path / "cut.mcap"
    data = next(bag.glob("*.mcap")).read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(McapScanError, match="cut"):
        scan(cut, {"/clock"})
    shutil.copytree(bag, tmp_path / "bag")
    (tmp_path / "bag" / "bag.mcap").write_bytes(data[: len(data) - 100])  # footer gone
    with pytest.raises(McapScanError):
        scan(tmp_path / "bag" / "bag.mcap", {"/clock"})


def test_the_column_reader_refuses_truncated_and_big_endian_messages():
    msg = np.frombuffer(b"\x00\x01\x00\x00" + (7).to_bytes(4, "little") + b"\x00" * 4, dtype=np.uint8)
    buf = np.concatenate((msg, msg))
    r = ColumnReader(buf, np.array([0, 12]), np.array([12, 12]), "m")
    assert r.u32().tolist() == [7, 7]
    with pytest.raises(ColumnError, match="m: truncated"):
        r.f64s(1)
    with pytest.raises(ColumnError, match="truncated"):
        ColumnReader(buf, np.array([0, 12]), np.array([12, 8]), "m").f64s(1)
    be = buf.copy()
    be[13] = 0  # CDR_BE
    with pytest.raises(ColumnError, match="little-endian"):
        ColumnReader(be, np.array([0, 12]), np.array([12, 12]), "m")
    with pytest.raises(ColumnError, match="sequence lengths vary"):
        two = np.concatenate(
            (msg, np.frombuffer(b"\x00\x01\x00\x00" + (1).to_bytes(4, "little") + b"\x00" * 12, np.uint8))
        )
        ColumnReader(two, np.array([0, 12]), np.array([12, 20]), "m").f64_seq()
