"""`./spfp bag reindex DIR`: make a bag readable again after its recorder died without closing it
(SIGKILL, power loss).

A killed recorder leaves its data file without an index (MCAP: no summary or footer, maybe a cut last
record; sqlite3: the last uncommitted transaction is gone) and no metadata.yaml, which is written only by a
clean close. Everything the recorder flushed (every 0.5 s, see bag_record) is recovered: the records are
read in order up to the first damaged one and written into a new, finalized data file with its
metadata.yaml. The damaged file is kept beside it as `<file>.damaged`; nothing is deleted.
"""

from __future__ import annotations

import shutil
import sqlite3
import struct
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import get_types_from_msg

from .bag_read import BagError
from .bag_writer import JazzyWriter
from .msgdefs import typestore


class Topic(NamedTuple):
    name: str
    msgtype: str
    msgdef: str
    qos: str  # offered_qos_profiles as stored (YAML)


def _mcap_records(path: Path) -> tuple[dict[int, Topic], list[tuple[int, int, bytes]], str | None]:
    """(channels, messages (channel id, log time, data), why the scan stopped early or None)."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    schemas: dict[int, Schema] = {}
    channels: dict[int, Topic] = {}
    messages: list[tuple[int, int, bytes]] = []
    stop = None
    with path.open("rb") as f:
        try:
            for rec in StreamReader(f, skip_magic=False, emit_chunks=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    sch = schemas.get(rec.schema_id)
                    if sch is None:
                        continue
                    qos = rec.metadata.get("offered_qos_profiles", "")
                    channels[rec.id] = Topic(rec.topic, sch.name, sch.data.decode(), qos)
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    messages.append((rec.channel_id, rec.log_time, bytes(rec.data)))
        except (McapError, EOFError, ValueError, OSError, struct.error) as err:  # a cut or damaged record
            stop = f"{type(err).__name__}: {err}" if str(err) else type(err).__name__
    return channels, messages, stop


def _sqlite_records(path: Path) -> tuple[dict[int, Topic], Iterator[tuple[int, int, bytes]], str | None]:
    """A killed writer may leave a hot rollback journal that sqlite must replay (write) before reading:
    the database and its journal are copied aside and opened there, so the bag itself is not touched."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / path.name
        shutil.copy2(path, copy)
        for suffix in ("-journal", "-wal"):
            side = path.with_name(path.name + suffix)
            if side.is_file():
                shutil.copy2(side, copy.with_name(copy.name + suffix))
        db = None
        try:
            db = sqlite3.connect(copy)
            sql = "SELECT topic_type, encoded_message_definition FROM message_definitions"
            defs = dict(db.execute(sql))
            topics = {
                i: Topic(name, typ, defs.get(typ, ""), qos or "")
                for i, name, typ, qos in db.execute("SELECT id, name, type, offered_qos_profiles FROM topics")
            }
            rows = db.execute("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id").fetchall()
        except sqlite3.DatabaseError as err:
            raise BagError(f"{path}: not a readable sqlite3 bag ({err})") from None
        finally:
            if db is not None:
                db.close()
    return topics, iter(rows), None


def reindex(bag: Path) -> str:
    """Repair `bag` in place; returns a one-line report. BagError if there is nothing to repair from."""
    if not bag.is_dir():
        raise BagError(f"{bag}: no such bag folder")
    if (bag / "metadata.yaml").is_file():
        raise BagError(f"{bag}: has a metadata.yaml already (it was closed cleanly); nothing to reindex")
    data = sorted(bag.glob("*.mcap")) + sorted(bag.glob("*.db3"))
    if len(data) != 1:
        raise BagError(f"{bag}: expected one .mcap or .db3 data file, found {[p.name for p in data]}")
    src = data[0]
    storage = "mcap" if src.suffix == ".mcap" else "sqlite3"
    if storage == "mcap":
        topics, messages, stop = _mcap_records(src)
    else:
        topics, messages, stop = _sqlite_records(src)
    if not topics:
        raise BagError(f"{src}: no readable topic in it" + (f" ({stop})" if stop else ""))
    store = typestore()
    with tempfile.TemporaryDirectory(dir=bag.parent, prefix=f".{bag.name}.reindex-") as tmp:
        out = Path(tmp) / bag.name
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        count = 0
        with JazzyWriter(out, version=9, storage_plugin=plugin) as w:
            conns = {}
            for cid, t in topics.items():
                if t.msgtype not in store.types:  # a type we do not ship: from the definition in the bag
                    try:
                        store.register(get_types_from_msg(t.msgdef, t.msgtype))
                    except Exception as err:  # noqa: BLE001 - any parse failure: that topic is lost, say so
                        raise BagError(f"{src}: cannot parse the stored definition of {t.msgtype} ({err})") from None
                conns[cid] = w.add_connection(
                    t.name, t.msgtype, typestore=store, offered_qos_profiles=parse_qos(t.qos) if t.qos else ()
                )
            for cid, ns, raw in messages:
                if cid in conns:
                    w.write(conns[cid], ns, raw)
                    count += 1
        src.rename(src.with_name(src.name + ".damaged"))
        for side in (src.with_name(src.name + s) for s in ("-journal", "-wal")):
            if side.is_file():
                side.rename(side.with_name(side.name + ".damaged"))
        new = sorted(f.name for f in out.iterdir() if f.name != "metadata.yaml")
        for f in out.iterdir():
            shutil.move(str(f), bag / f.name)
    note = f"; the scan stopped at a damaged record ({stop})" if stop else ""
    return (
        f"reindexed {bag}: {count} messages on {len(topics)} topics recovered into {', '.join(new)} "
        f"(custom data such as the stored scenario is written only by a clean close: not recoverable){note}"
    )
