"""MCAP storage with chunk compression for the bag writers (docs/BAGS.md, "Compression").

``rosbags``' own MCAP storage writes uncompressed chunks (or zstd without chunk CRCs),
so the bag tools plug this storage into ``rosbags``' rosbag2 ``Writer`` instead: the
Writer still owns the connections, QoS, type hashes and ``metadata.yaml`` (version 9),
and this class writes the ``.mcap`` with the ``mcap`` package's Writer, whose chunks
carry a CRC-32 of their uncompressed data.

The presets are named after rosbag2 Jazzy's MCAP storage preset profiles
(``rosbag2_storage_mcap``'s ``SetOptionsForPreset``):

============== =================================== ======================================
preset         rosbag2 Jazzy                       here
============== =================================== ======================================
``none``       no compression, 768 KiB chunks      no compression, 768 KiB chunks, CRCs
``zstd_fast``  zstd "Fastest", 768 KiB, no CRC     zstd level 1, 768 KiB chunks, CRCs
``zstd_small`` zstd "Slowest", 4 MiB chunks, CRC   zstd level 9, 4 MiB chunks, CRCs
``lz4``        (no preset; mcap's lz4 chunks)      lz4 frame, 768 KiB chunks, CRCs
============== =================================== ======================================

zstd_small uses level 9, not 19: on these bags level 19 is ~10 % smaller than level 6-9
at 30-50x the compression time (slower than real time on a loaded 2-core machine).
Chunk CRCs are kept on every preset (the project asks for them; rosbag2's ``zstd_fast``
drops them for speed). As rosbag2 does for storage-level compression, ``metadata.yaml``
says ``compression_format: ''`` and ``compression_mode: ''``: the compression is inside
the MCAP chunks, which every MCAP reader undoes by itself.

Nothing here embeds a wall-clock time: the same messages give the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gyro_sim_ros.bag.interrupts import raise_if_interrupted

#: mcap's default (and rosbag2's zstd_fast) chunk size [bytes of uncompressed records].
_CHUNK_DEFAULT = 768 * 1024


@dataclass(frozen=True)
class CompressionPreset:
    """How the chunks of an MCAP bag are compressed.

    Attributes
    ----------
    name : str
        The ``--compression`` choice.
    codec : str
        MCAP chunk compression: ``''``, ``zstd`` or ``lz4``.
    level : int
        zstd level (ignored for other codecs).
    chunk_size : int
        Target uncompressed chunk size [bytes].
    """

    name: str
    codec: str
    level: int
    chunk_size: int


PRESETS = {p.name: p for p in (
    CompressionPreset("none", "", 0, _CHUNK_DEFAULT),
    CompressionPreset("zstd_fast", "zstd", 1, _CHUNK_DEFAULT),
    CompressionPreset("zstd_small", "zstd", 9, 4 * 1024 * 1024),
    CompressionPreset("lz4", "lz4", 0, _CHUNK_DEFAULT),
)}
"""The ``--compression`` choices by name."""

DEFAULT_COMPRESSION = "zstd_fast"
"""The writers' default preset."""


def preset(name: str) -> CompressionPreset:
    """Return the preset ``name``.

    Raises
    ------
    InputError
        Not one of :data:`PRESETS`.
    """
    from gyro_sim_ros.errors import InputError
    if name not in PRESETS:
        raise InputError(f"compression {name!r} is not one of {', '.join(PRESETS)}")
    return PRESETS[name]


class _LevelledZstd:
    """Stands in for the ``zstandard`` module in ``mcap.writer``: compress at one level.

    The mcap Writer calls ``zstandard.compress(chunk)`` (zstd's default level 3); this
    object is put in its place around each call into the writer, so a preset's level
    applies (single-threaded: the bag tools write from one thread).
    """

    def __init__(self, level: int) -> None:
        import zstandard
        self._compressor = zstandard.ZstdCompressor(level=level)

    def compress(self, data: bytes) -> bytes:
        """Return ``data`` compressed as one zstd frame (content size included)."""
        return self._compressor.compress(data)


def _mcap_writer(stream, chosen: CompressionPreset):
    """Return an mcap Writer (with bulk writes) on ``stream`` with chunk CRCs, compressing as ``chosen`` says."""
    from mcap.writer import CompressionType, IndexType

    from gyro_sim_ros.bag.batched_writes import BulkMcapWriter
    kind = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}.get(
        chosen.codec, CompressionType.NONE)
    # No attachment index: the bags have no attachments, and an empty index group would
    # leave a summary offset to nothing (pymcap-cli doctor: SUMMARY_OFFSET_WITHOUT_GROUP).
    indexes = IndexType.CHUNK | IndexType.MESSAGE | IndexType.METADATA
    return BulkMcapWriter(stream, chunk_size=chosen.chunk_size, compression=kind,
                  index_types=indexes, enable_crcs=True)


class McapStorage:
    """A rosbags ``StorageWriter`` writing ``<folder>/<folder name>.mcap`` with the mcap Writer.

    Made by :func:`storage_class` for one preset; ``rosbags``' Writer calls
    ``add_msgtype``, ``add_connection``, ``write``, ``close`` and ``abort``.
    """

    preset: CompressionPreset = PRESETS["none"]

    def __init__(self, path: Path, compression) -> None:      # compression: rosbags' mode
        self.path = path / f"{path.name}.mcap"
        self._stream = self.path.open("xb")
        self._writer = _mcap_writer(self._stream, self.preset)
        self._zstd = _LevelledZstd(self.preset.level) if self.preset.codec == "zstd" else None
        self._writer.start(profile="ros2", library="gyro_sim_ros")
        self._schemas: dict[str, int] = {}

    def _use_level(self) -> None:
        if self._zstd is not None:
            from mcap import writer as mcap_writer
            mcap_writer.zstandard = self._zstd

    def add_msgtype(self, connection) -> None:
        """Register the schema (message definition) of ``connection``'s type."""
        from rosbags.interfaces import MessageDefinitionFormat
        encoding = ("ros2msg" if connection.msgdef.format == MessageDefinitionFormat.MSG
                    else "ros2idl")
        self._schemas[connection.msgtype] = self._writer.register_schema(
            connection.msgtype, encoding, connection.msgdef.data.encode())

    def add_connection(self, connection, offered_qos_profiles: str) -> None:
        """Register ``connection`` as an MCAP channel (QoS and type hash as rosbag2 Jazzy)."""
        metadata = {"offered_qos_profiles": offered_qos_profiles}
        if connection.digest:
            metadata["topic_type_hash"] = connection.digest
        channel_id = self._writer.register_channel(
            connection.topic, connection.ext.serialization_format,
            self._schemas[connection.msgtype], metadata)
        if channel_id != connection.id:      # rosbags numbers connections from 1 too
            raise RuntimeError(f"channel id {channel_id} != connection id {connection.id}")

    def write(self, connection, timestamp: int, data) -> None:
        """Write one message, logged and published at ``timestamp`` [ns].

        A Ctrl-C / SIGTERM noted since the last message is raised first, before any byte
        of this one is written (:mod:`gyro_sim_ros.bag.interrupts`).
        """
        raise_if_interrupted()
        self._use_level()
        self._writer.add_message(connection.id, timestamp, bytes(data), timestamp)

    def write_frames(self, frames) -> None:
        """Write :class:`~gyro_sim_ros.bag.message_frames.MessageFrames` as :meth:`write` of each would.

        A noted Ctrl-C / SIGTERM is left to the caller, which raises it after the batch
        (:class:`~gyro_sim_ros.bag.batched_writes.BatchedWriter`: batches of whole samples).
        """
        self._use_level()
        self._writer.add_frames(frames)

    def close(self, version: int, metadata: str) -> None:
        """Finish the file: last chunk, rosbag2 metadata record, summary, footer."""
        self._use_level()
        self._writer.add_metadata("rosbag2", {"serialized_metadata": metadata})
        self._writer.finish()
        self._stream.close()

    def abort(self) -> None:
        """Close the file without a summary."""
        self._stream.close()


def storage_class(name: str) -> type[McapStorage]:
    """Return a :class:`McapStorage` subclass writing with preset ``name``."""
    chosen = preset(name)
    return type(f"McapStorage_{chosen.name}", (McapStorage,), {"preset": chosen})


__all__ = ["CompressionPreset", "PRESETS", "DEFAULT_COMPRESSION", "preset", "McapStorage",
           "storage_class"]
