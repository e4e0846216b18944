"""rosbag2 folders through ``rosbags``: what the bag tools share (internal).

Opening and reading a folder, choosing an input topic, writing a new folder,
and the error rule of every bag tool: any read or write failure is an
:class:`~gyro_sim_ros.errors.InputError` naming the bag, raised ``from None``
(no traceback of the library's internals), and a bag that failed half-way is
removed, so no corrupt bag is left behind.
"""

from __future__ import annotations

import shutil
from contextlib import contextmanager
from pathlib import Path
from typing import Collection, Iterator

from gyro_sim_ros.bag.interrupts import ignored_interrupts
from gyro_sim_ros.errors import InputError

_TYPESTORE = None


def typestore():
    """Return the rosbags type store of ROS 2 Jazzy (built once per process)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def sensor_qos(depth: int):
    """Return a reliable, volatile, keep-last ``depth`` publisher's QoS (what a sensor offers)."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    zero = QosTime(0, 0)        # rmw "unspecified": the default (infinite) deadline etc.
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE, QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


# --------------------------------------------------------------------------- #
# Writing
# --------------------------------------------------------------------------- #
def prepare_out_dir(out_dir: object) -> Path:
    """Return ``out_dir`` as a Path that does not exist, its parents created.

    An existing empty folder is removed (rosbags creates the folder itself).

    Raises
    ------
    InputError
        ``out_dir`` exists and is a file or a non-empty folder, or cannot be created.
    """
    path = Path(out_dir)
    if path.exists() or path.is_symlink():
        if not path.is_dir():
            raise InputError(f"output {str(path)!r} exists and is not a folder")
        if any(path.iterdir()):
            raise InputError(f"output folder {str(path)!r} exists and is not empty; "
                             f"choose a new folder (rosbag2 writes a whole folder)")
        path.rmdir()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the parent folder of {str(path)!r}: {exc}") from None
    return path


def _write_error(path: Path, exc: BaseException) -> InputError:
    return InputError(f"cannot write the bag {str(path)!r}: {exc}")


def _open_writer(path: Path, storage: str, compression: str):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.errors import WriterError

    from gyro_sim_ros.bag.mcap_storage import storage_class

    class CompressedWriter(Writer):      # rosbags' Writer, its MCAP storage ours
        STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS,
                           StoragePlugin.MCAP: storage_class(compression)}

    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    writer = CompressedWriter(path, version=9, storage_plugin=plugin)
    try:
        writer.open()
    except (WriterError, OSError) as exc:
        raise _write_error(path, exc) from None
    return writer


@contextmanager
def bag_writer(path: Path, storage: str, compression: str = "zstd_fast",
               finalize_on_interrupt: bool = False) -> Iterator:
    """Open a rosbags Writer of a new rosbag2 folder ``path`` (metadata version 9).

    It is closed at the end of the ``with`` block.

    If the block (or closing) fails, the writer is aborted and ``path`` removed; a write
    error (disk full, permissions) is re-raised as InputError, anything else as it is.
    An interrupt (Ctrl-C, or SIGTERM under
    :func:`~gyro_sim_ros.bag.interrupts.deferred_interrupts`) with
    ``finalize_on_interrupt`` closes the bag normally instead (what was written so far,
    its metadata matching it) and is re-raised.

    Parameters
    ----------
    path : Path
        From :func:`prepare_out_dir`.
    storage : str
        ``mcap`` or ``sqlite3``.
    compression : str
        MCAP chunk compression preset (:data:`gyro_sim_ros.bag.mcap_storage.PRESETS`).
    finalize_on_interrupt : bool
        Keep (finalize) the bag when interrupted.
    """
    from rosbags.rosbag2.errors import WriterError
    writer = _open_writer(path, storage, compression)
    try:
        yield writer
        writer.close()
    except KeyboardInterrupt:
        if not finalize_on_interrupt:
            _discard(writer, path)
            raise
        with ignored_interrupts():
            writer.close()
        raise
    except BaseException as exc:
        _discard(writer, path)
        if isinstance(exc, (WriterError, OSError)):
            raise _write_error(path, exc) from None
        raise


def _discard(writer, path: Path) -> None:
    writer.abort()
    shutil.rmtree(path, ignore_errors=True)


# --------------------------------------------------------------------------- #
# Reading
# --------------------------------------------------------------------------- #
def _read_error(path: Path, exc: BaseException) -> InputError:
    reason = str(exc) or type(exc).__name__
    return InputError(f"cannot read the bag {str(path)!r}: {reason}")


def _truncated_mcap(path: Path) -> Path | None:
    """Return the truncated MCAP file of bag ``path`` (a folder or an .mcap), or None."""
    from gyro_sim_ros.bag.recover import is_truncated, mcap_of_folder
    mcap_path = mcap_of_folder(path) if path.is_dir() else path
    if mcap_path is None or mcap_path.suffix != ".mcap":
        return None
    try:
        return mcap_path if is_truncated(mcap_path) else None
    except OSError:
        return None


def _open_reader(path: Path, strict: bool):
    from rosbags.rosbag2 import Reader

    from gyro_sim_ros.bag.recover import open_recovered
    if not path.exists():
        raise InputError(f"cannot read the bag {str(path)!r}: no such file or folder")
    truncated = _truncated_mcap(path)
    if truncated is not None:           # a crashed recorder's file: its complete chunks
        return open_recovered(path, truncated, strict)
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise InputError(f"cannot read the bag {str(path)!r}: not a rosbag2 folder "
                         f"(no metadata.yaml)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:     # rosbags' ReaderError, and whatever corrupt files raise
        raise _read_error(path, exc) from None
    return reader


@contextmanager
def bag_reader(in_dir: object, strict: bool = False) -> Iterator:
    """Open a rosbags Reader of the rosbag2 folder ``in_dir`` (mcap or sqlite3).

    It is closed at the end of the ``with`` block. A truncated MCAP file (a recorder that
    was killed: no end magic, maybe no metadata.yaml) is read up to its last complete
    chunk by a :class:`~gyro_sim_ros.bag.recover.RecoveredReader` (its ``recovery`` says
    how much), unless ``strict``.

    Raises
    ------
    InputError
        Missing path, no or bad metadata.yaml, missing or corrupt storage file; a
        truncated file with ``strict`` or with nothing recoverable.
    """
    reader = _open_reader(Path(in_dir), strict)
    try:
        yield reader
    finally:
        reader.close()


def recovery_of(reader):
    """Return the :class:`~gyro_sim_ros.bag.recover.Recovery` of a recovered reader, else None."""
    return getattr(reader, "recovery", None)


def storage_of(reader) -> str:
    """Return 'sqlite3' if every storage file of ``reader`` is sqlite3, else 'mcap'."""
    from rosbags.rosbag2.storage_sqlite3 import Sqlite3Reader
    storage = reader.storage
    parts = getattr(storage, "storages", None) or [storage]
    return "sqlite3" if all(isinstance(s, Sqlite3Reader) for s in parts) else "mcap"


def messages(reader, connections, path: Path) -> Iterator[tuple]:
    """Yield (connection, log time [ns], raw CDR bytes) of ``connections`` in log-time order.

    Raises
    ------
    InputError
        A read error (corrupt chunk, truncated file, bad index).
    """
    try:
        iterator = iter(reader.messages(connections=connections))
    except Exception as exc:
        raise _read_error(path, exc) from None
    while True:
        try:
            item = next(iterator)
        except StopIteration:
            return
        except Exception as exc:
            raise _read_error(path, exc) from None
        yield item


# --------------------------------------------------------------------------- #
# Topic and type resolution
# --------------------------------------------------------------------------- #
def _topics_of_types(reader, types: Collection[str]) -> dict[str, set]:
    supported: dict[str, set] = {}
    for conn in reader.connections:
        if conn.msgtype in types:
            supported.setdefault(conn.topic, set()).add(conn.msgtype)
    return supported


def _check_named_topic(reader, topic: str, supported: dict, path: Path, kinds: str,
                       listing: str) -> None:
    if topic in supported:
        return
    present = {c.topic: c.msgtype for c in reader.connections}
    if topic in present:
        raise InputError(f"topic {topic!r} of bag {str(path)!r} has type "
                         f"{present[topic]}, not a supported input type ({kinds})")
    raise InputError(f"bag {str(path)!r} has no topic {topic!r}; input topics: "
                     f"{listing or 'none'}")


def _only_topic(reader, supported: dict, path: Path, kinds: str, listing: str) -> str:
    if not supported:
        present = ", ".join(sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections}))
        raise InputError(f"bag {str(path)!r} has no topic of a supported input type "
                         f"({kinds}); it has: {present or 'no topics'}")
    if len(supported) > 1:
        raise InputError(f"bag {str(path)!r} has several input topics: {listing}; "
                         f"choose one (topic / --topic)")
    return next(iter(supported))


def select_topic(reader, topic: str | None, path: Path,
                 types: Collection[str], not_chosen: Collection[str] = ()) -> tuple[str, str, list]:
    """Find the input topic of a bag: ``topic``, or the bag's only topic of one of ``types``.

    Topics in ``not_chosen`` are never picked automatically (they may still be named).

    Returns
    -------
    (str, str, list)
        The topic, its ROS 2 type and its connections in ``reader``.

    Raises
    ------
    InputError
        No such topic, a topic of another type, none or several candidates, or a topic
        carrying several types.
    """
    supported = _topics_of_types(reader, types)
    listing = ", ".join(f"{t} ({'/'.join(sorted(m))})" for t, m in sorted(supported.items()))
    kinds = ", ".join(types)
    if topic is None:
        candidates = {t: m for t, m in supported.items() if t not in not_chosen}
        topic = _only_topic(reader, candidates or supported, path, kinds, listing)
    else:
        _check_named_topic(reader, topic, supported, path, kinds, listing)
    found = supported[topic]
    if len(found) > 1:
        raise InputError(f"topic {topic!r} of bag {str(path)!r} carries several types: "
                         f"{', '.join(sorted(found))}")
    msgtype = next(iter(found))
    conns = [c for c in reader.connections if c.topic == topic and c.msgtype == msgtype]
    return topic, msgtype, conns


__all__ = ["typestore", "sensor_qos", "prepare_out_dir", "bag_writer", "bag_reader",
           "storage_of", "messages", "select_topic", "recovery_of"]
