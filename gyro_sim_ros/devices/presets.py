"""The shipped device files and the lookup of a ``--device`` argument.

Shipped: config/devices/*.yaml, installed to share/gyro_sim_ros/config/devices. A ``--device``
argument is a path to a YAML file or a shipped name.
"""

from __future__ import annotations

from pathlib import Path

from gyro_sim_ros.devices.file import DeviceFile, DeviceFileError, read_device_file
from gyro_sim_ros.shared_files import config_directory

#: The grade presets, fitted by ``gyro-sim device fit`` (docs/DEVICES.md), and the paper's device.
PRESET_NAMES = ("paper_table3", "consumer", "automotive", "tactical")


def device_directory() -> Path:
    """Return the folder of the shipped device files (``shared_files.config_directory``)."""
    return config_directory("devices")


def shipped_names() -> list[str]:
    """Names of the device files in :func:`device_directory` (sorted)."""
    return sorted(p.stem for p in device_directory().glob("*.yaml"))


def device_path(name_or_path: str) -> Path:
    """Return the file a ``--device`` argument means: an existing path, or a shipped name."""
    text = str(name_or_path)
    path = Path(text)
    if path.suffix.lower() in (".yaml", ".yml") or path.exists() or "/" in text:
        return path
    shipped = device_directory() / f"{text}.yaml"
    if not shipped.is_file():
        raise DeviceFileError(f"{text!r} is neither a device file nor a shipped device "
                              f"(shipped: {', '.join(shipped_names()) or 'none found'})")
    return shipped


def load_device(name_or_path: str) -> DeviceFile:
    """Read and validate the device a ``--device`` argument names."""
    return read_device_file(device_path(name_or_path))
