"""The embedded run's bag writer (columns of CDR laid out as MCAP with numpy) gives the same bag as
rosbags' writer message by message (tests/reference_bag_write.py): payloads, timestamps, metadata and
the stored scenario; its chunks compressed (zstd by default, lz4 or none on request), read back the same
by rosbags and by the mcap library."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from reference_bag_write import write_bag as reference_write_bag
from rosbags.highlevel import AnyReader
from spfp_bags.bag_write import write_bag
from spfp_bags.msgdefs import typestore

from spfp_bags import cdr_columns
from spfp_core.runs.embedded import EmbeddedRun
from spfp_core.runs.scenario import default_scenario_path, load_scenario


@pytest.fixture(scope="module")
def log():
    """1.2 s of the paper scenario, switched twice on the way (each constraint its own message layout)."""
    sc = load_scenario(default_scenario_path())
    sc = sc.with_options(duration=1.2, schedule=((0.0, "line"), (0.4, "circle"), (0.9, "periodic")))
    return EmbeddedRun(sc).run()


def _messages(bag: Path) -> list[tuple[str, int, bytes]]:
    with AnyReader([bag]) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


def _mcap_messages(bag: Path) -> list[tuple[str, int, bytes]]:
    from mcap.reader import make_reader

    with next(bag.glob("*.mcap")).open("rb") as f:
        return [(ch.topic, m.log_time, bytes(m.data)) for _, ch, m in make_reader(f).iter_messages()]


def _chunk_compressions(bag: Path) -> list[str]:
    """The compression field of each chunk record of the bag's MCAP file, as the mcap library reads it."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    with next(bag.glob("*.mcap")).open("rb") as f:
        return [r.compression for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]


def _metadata(bag: Path) -> dict:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())
    return info["rosbag2_bagfile_information"]


@pytest.mark.parametrize("every", [1, 3])
def test_the_bulk_writer_gives_rosbags_bag_message_for_message(log, tmp_path, every):
    text = default_scenario_path().read_text()
    ours, ref = tmp_path / "ours" / "bag", tmp_path / "ref" / "bag"  # one name: the metadata names the file
    ours.parent.mkdir()
    ref.parent.mkdir()
    n_ours = write_bag(log, ours, text, every=every)
    n_ref = reference_write_bag(log, ref, text, every=every)
    assert n_ours == n_ref == 8 * len(range(0, len(log.t), every))
    mine, theirs = _messages(ours), _messages(ref)
    assert len(mine) == len(theirs) == n_ref
    assert [m[:2] for m in mine] == [m[:2] for m in theirs]  # topics and timestamps, in order
    diff = [i for i, (a, b) in enumerate(zip(mine, theirs, strict=True)) if a[2] != b[2]]
    assert not diff, f"{len(diff)} payloads differ, first {mine[diff[0]][:2]}"
    assert _metadata(ours) == _metadata(ref)
    assert _metadata(ours)["custom_data"]["spfp.scenario"] == text
    # every layout of the run made it into the bag
    status = [raw for topic, _, raw in mine if topic == "/sync/status"]
    names = {typestore().deserialize_cdr(raw, "spfp_msgs/msg/SyncStatus").constraint for raw in status}
    assert names == {log.constraint_names[i] for i in set(log.constraint[::every].tolist())}
    assert len(names) >= 2


def test_columns_match_rosbags_serializer_for_values_of_every_sign_and_size():
    ts = typestore()
    T = ts.types
    rng = np.random.default_rng(3)
    n = 5
    ns = np.array([0, 1, 999_999_999, 1_000_000_000, 123_456_789_012], dtype=np.int64)
    values = rng.normal(size=(n, 6)) * 10.0 ** rng.integers(-12, 12, size=(n, 6))
    values[0, 0] = np.nan  # a bag records what the run did, non-finite values included
    rows = cdr_columns.sync_status(ns, "f", "a_name", "kind", values, 2, 0.25)
    for k in range(n):
        msg = T["spfp_msgs/msg/SyncStatus"](
            header=T["std_msgs/msg/Header"](
                stamp=T["builtin_interfaces/msg/Time"](sec=int(ns[k] // 10**9), nanosec=int(ns[k] % 10**9)),
                frame_id="f",
            ),
            constraint="a_name", kind="kind", g=values[k, 0], e1=values[k, 1], e2=values[k, 2],
            e_v=values[k, 3], v_ref=values[k, 4], grad_norm=values[k, 5], team=2, peer_age=0.25,
        )  # fmt: skip
        assert rows[k].tobytes() == bytes(ts.serialize_cdr(msg, "spfp_msgs/msg/SyncStatus"))


@pytest.mark.parametrize("compression", [None, "zstd", "lz4"])
def test_the_bags_chunks_are_compressed_and_read_back_the_same_by_rosbags_and_the_mcap_library(
    log, tmp_path, compression
):
    text = default_scenario_path().read_text()
    packed, plain = tmp_path / "packed" / "bag", tmp_path / "plain" / "bag"  # one name: the metadata names the file
    packed.parent.mkdir()
    plain.parent.mkdir()
    write_bag(log, packed, text, **({} if compression is None else {"compression": compression}))
    write_bag(log, plain, text, compression="none")
    chunks = _chunk_compressions(packed)
    assert len(chunks) >= 2 and set(chunks) == {compression or "zstd"}  # zstd unless asked otherwise
    assert set(_chunk_compressions(plain)) == {""}
    size = {b: next(b.glob("*.mcap")).stat().st_size for b in (packed, plain)}
    assert size[packed] < 0.5 * size[plain]
    # chunk compression is the storage's own: metadata.yaml is that of the uncompressed bag (no file or
    # message compression named in it)
    assert _metadata(packed) == _metadata(plain)
    assert _metadata(packed)["compression_mode"] == _metadata(packed)["compression_format"] == ""
    mine = _messages(packed)
    assert len(mine) == 8 * len(log.t)
    assert mine == _messages(plain)
    assert _mcap_messages(packed) == _mcap_messages(plain)
    assert sorted(_mcap_messages(packed)) == sorted(mine)


def test_an_unknown_chunk_compression_is_refused_before_the_bag_folder_is_made(log, tmp_path):
    with pytest.raises(ValueError, match="'gzip': expected one of zstd, lz4, none"):
        write_bag(log, tmp_path / "bag", "", compression="gzip")
    assert not (tmp_path / "bag").exists()
