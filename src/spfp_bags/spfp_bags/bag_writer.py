"""rosbags' Writer for every bag spfp writes (the recorder, reindex, the embedded run).

- metadata.yaml names the ROS distribution of the messages, as rosbag2 does (`ROS Distro: jazzy` in `bag
  info`), where rosbags names itself. The storage file's own copy of the metadata (MCAP) or its schema
  table (SQLite) keeps rosbags' word: rosbag2 and rosbags read the folder's metadata.yaml.
- An MCAP file's chunks are compressed (zstd by default; lz4 or none on request), the chunk compression
  rosbag2's MCAP storage writes with its `zstd_fast` and `zstd_small` presets: each chunk record says how
  it is compressed, the summary, the message indexes and metadata.yaml stay as they are (metadata.yaml's
  compression_mode stays empty: that field is rosbag2's file and message compression, which needs the
  whole file or each message decompressed). Every MCAP reader decompresses chunks itself: rosbag2,
  rosbags, the mcap library, and our own scanner (mcap_scan)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import McapWriter

ROS_DISTRO = "jazzy"  # the distribution of the rclpy wheels and message definitions in requirements.txt

CHUNK_COMPRESSIONS = ("zstd", "lz4", "none")
DEFAULT_COMPRESSION = "zstd"
# zstd's level 1 (mcap's "Default"): 5.5x smaller for 1.4 ms of CPU per MiB of chunk here; level 3 (zstd's
# and rosbags' default) 3 % smaller for 40 % more CPU, lz4 25 % larger for half the CPU (docs/bags.md)
ZSTD_LEVEL = 1


def chunk_compressor(compression: str) -> tuple[str, Callable[[bytes], bytes]]:
    """The MCAP chunk record's compression field for `compression` (one of CHUNK_COMPRESSIONS) and the
    function that compresses a chunk's records."""
    if compression == "zstd":
        import zstandard

        return "zstd", zstandard.ZstdCompressor(level=ZSTD_LEVEL).compress
    if compression == "lz4":
        import lz4.frame

        return "lz4", lz4.frame.compress  # the frame format (the MCAP specification's), its fast mode
    if compression == "none":
        return "", bytes
    raise ValueError(f"chunk compression {compression!r}: expected one of {', '.join(CHUNK_COMPRESSIONS)}")


class JazzyWriter(Writer):
    def __init__(
        self,
        path: Path | str,
        *,
        version: int,
        storage_plugin: StoragePlugin = StoragePlugin.SQLITE3,
        compression: str = DEFAULT_COMPRESSION,
    ) -> None:
        """rosbags' Writer; `compression` is that of an MCAP file's chunks (ignored for SQLite)."""
        self.chunk_compression = chunk_compressor(compression)  # a bad name fails before the folder is made
        super().__init__(path, version=version, storage_plugin=storage_plugin)  # type: ignore[arg-type]

    def open(self) -> None:
        super().open()
        if isinstance(self.storage, McapWriter):  # nothing is written to a chunk before the first close_chunk
            self.storage.compression, self.storage.compressor = self.chunk_compression

    def close(self) -> None:
        super().close()
        text = self.metapath.read_text()
        fixed = text.replace("\n  ros_distro: rosbags\n", f"\n  ros_distro: {ROS_DISTRO}\n")
        if fixed != text:
            tmp = self.metapath.with_suffix(".yaml.tmp")
            tmp.write_text(fixed)
            tmp.replace(self.metapath)
