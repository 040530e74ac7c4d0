"""Bags read a column at a time (mcap_scan + cdr_columns) give the same Trace as read message by message
with rosbags; bags the columns cannot read (compressed, SQLite) are read message by message."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
from spfp_bags.bag_read import read_trace
from spfp_bags.bag_write import write_bag
from spfp_bags.cdr_columns import ColumnError, ColumnReader
from spfp_bags.mcap_scan import McapScanError, scan
from trace_compare import assert_traces_equal

from spfp_core.embedded import EmbeddedRun
from spfp_core.scenario import default_scenario_path, load_scenario


@pytest.fixture(scope="module")
def bag(tmp_path_factory) -> Path:
    """1 s of the paper scenario with a switch at 0.5 s."""
    sc = load_scenario(default_scenario_path()).with_options(duration=1.0, schedule=((0.0, "line"), (0.5, "circle")))
    out = tmp_path_factory.mktemp("read") / "bag"
    write_bag(EmbeddedRun(sc).run(), out, default_scenario_path().read_text())
    return out


def _copy(src: Path, out: Path, storage: StoragePlugin, compressed: bool) -> Path:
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


def test_columns_and_messages_give_the_same_trace(bag):
    fast, slow = read_trace(bag), read_trace(bag, columns=False)
    assert_traces_equal(fast, slow)
    assert set(fast.status_constraint) == {"line", "circle"}
    assert len(fast.odom_t) == 1001


@pytest.mark.parametrize(("storage", "compressed"), [(StoragePlugin.MCAP, True), (StoragePlugin.SQLITE3, False)])
def test_a_bag_the_columns_cannot_read_is_read_message_by_message(bag, tmp_path, storage, compressed):
    other = _copy(bag, tmp_path / "bag", storage, compressed)
    if storage == StoragePlugin.MCAP:
        with pytest.raises(McapScanError, match="compressed"):
            scan(next(other.glob("*.mcap")), {"/clock"})
    assert_traces_equal(read_trace(other), read_trace(bag))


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
