"""Device files: a YAML document holding one emulated device (docs/DEVICES.md).

    format: gyro_sim_ros.device/1
    name: consumer
    description: free text
    sensor:          # the SensorConfig, every field (required)
      device: {beam: {...}, quality_factor_drive: ..., ...}
      drive: {...}
      electronics: {...}
      noise: {...}
      mounting: {misalignment_rad: [[...], [...], [...]], lever_arm_m: [...]}
    datasheet: {...}        # optional: the figures the device was fitted to (Datasheet)
    design: {...}           # optional: its physical design (BeamDesign)
    characterized: {...}    # optional: its emulated characterisation (MeasuredFigures)

Writing gives every field; reading takes missing fields from the dataclass defaults, so a
hand-written file may list only what differs. The round trip is exact: floats are written
with ``repr`` (shortest string that reads back bit-identical), tuples as lists, and
``load(dump(x)) == x``. Reading validates: unknown or duplicate keys, wrong types (a bool
is not a number, an integer field takes no 2.5), non-finite numbers and the dataclasses' own
range checks each raise :class:`DeviceFileError` naming the file and the key.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from dataclasses import dataclass
from pathlib import Path

import yaml

from gyro_sim_ros.devices.datasheet import Datasheet
from gyro_sim_ros.devices.design import BeamDesign
from gyro_sim_ros.devices.measure import MeasuredFigures
from gyro_sim_ros.errors import GyroSimError, InputError
from gyro_sim_ros.sensor.config import SensorConfig

FORMAT = "gyro_sim_ros.device/1"
MAX_FILE_BYTES = 1_000_000


class DeviceFileError(InputError):
    """A device file is unreadable, not valid YAML, or not a valid device (names file and key)."""


@dataclass(frozen=True)
class DeviceFile:
    """One device: its SensorConfig and where it came from."""

    name: str
    sensor: SensorConfig
    description: str = ""
    datasheet: Datasheet | None = None
    design: BeamDesign | None = None
    characterized: MeasuredFigures | None = None


# ---------------------------------------------------------------- dataclass <-> plain data
def to_plain(value: object) -> object:
    """Convert a dataclass tree to plain YAML data (dicts in field order, lists for tuples)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (tuple, list)):
        return [to_plain(v) for v in value]
    if isinstance(value, float):
        return float(value)
    return value


class _RejectError(Exception):
    """A value that does not fit its field (message: the reason)."""


def _number(value: object, integer: bool) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _RejectError(f"expected {'an integer' if integer else 'a number'}, got {type(value).__name__} {value!r}")
    if integer:
        if not isinstance(value, int):
            raise _RejectError(f"expected an integer, got {value!r}")
        return value
    if not math.isfinite(value):
        raise _RejectError(f"expected a finite number, got {value!r}")
    return float(value)


def _nested_floats(value: object) -> object:
    if isinstance(value, list):
        lengths = {len(v) for v in value if isinstance(v, list)}
        if len(lengths) > 1 or (lengths and not all(isinstance(v, list) for v in value)):
            raise _RejectError("expected a list of rows of equal length")
        return tuple(_nested_floats(v) for v in value)
    return _number(value, integer=False)


def _convert(value: object, hint: object, where: str, source: str) -> object:
    """``value`` as the type ``hint`` (a dataclass, float, int, bool, str, tuple or X | None)."""
    args = typing.get_args(hint)
    if type(None) in args:
        if value is None:
            return None
        (hint,) = [a for a in args if a is not type(None)]
    if dataclasses.is_dataclass(hint):
        return from_plain(hint, value, where, source)
    if hint is float or hint is int:
        return _number(value, integer=hint is int)
    if hint is bool:
        if not isinstance(value, bool):
            raise _RejectError(f"expected true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise _RejectError(f"expected a string, got {type(value).__name__} {value!r}")
        return value
    if hint is tuple:
        if not isinstance(value, list):
            raise _RejectError(f"expected a list, got {type(value).__name__} {value!r}")
        return _nested_floats(value)
    raise _RejectError(f"unsupported field type {hint!r}")


def from_plain(cls: type, data: object, where: str, source: str) -> object:
    """Build dataclass ``cls`` from plain data, validating (see module docstring)."""
    if not isinstance(data, dict):
        raise DeviceFileError(f"{source}: {where or 'document'}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names), key=str)
    if unknown:
        raise DeviceFileError(f"{source}: {where + '.' if where else ''}{unknown[0]}: unknown key "
                              f"(allowed: {', '.join(names)})")
    values = {}
    for name in names:
        if name in data:
            key = f"{where}.{name}" if where else name
            try:
                values[name] = _convert(data[name], hints[name], key, source)
            except _RejectError as exc:
                raise DeviceFileError(f"{source}: {key}: {exc}") from None
    try:
        return cls(**values)
    except DeviceFileError:
        raise
    except (GyroSimError, TypeError, ValueError) as exc:
        raise DeviceFileError(f"{source}: {where or 'document'}: {exc}") from None


# ---------------------------------------------------------------- YAML
class _Loader(yaml.SafeLoader):
    """Safe loader that rejects duplicate keys and reads 1e-14 (YAML 1.2) as a float."""


def _mapping(loader: _Loader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            mark = key_node.start_mark
            raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789"))


class _Dumper(yaml.SafeDumper):
    """Block style, except lists of numbers (vectors, matrix rows) on one line."""

    def represent_list(self, data):
        flow = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in data)
        return self.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _Dumper.represent_list)
_ORDER = ("name", "description", "datasheet", "design", "sensor", "characterized")


def device_file_text(device: DeviceFile) -> str:
    """Return the YAML text of a device file.

    Order: format, name, description, datasheet, design, sensor, characterized (absent optional
    sections left out).
    """
    plain = to_plain(device)
    ordered = {"format": FORMAT}
    ordered.update({key: plain[key] for key in _ORDER if plain[key] is not None})
    header = f"# gyro_sim_ros device file: {device.name}. Format and fields: docs/DEVICES.md.\n"
    return header + yaml.dump(ordered, Dumper=_Dumper, sort_keys=False, default_flow_style=False, width=100)


def parse_device_text(text: str, source: str = "<text>") -> DeviceFile:
    """Parse and validate device-file text (``source`` names it in errors)."""
    try:
        data = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise DeviceFileError(f"{source}: not valid YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        raise DeviceFileError(f"{source}: expected a mapping at the top level, got {type(data).__name__}")
    data = dict(data)
    fmt = data.pop("format", None)
    if fmt != FORMAT:
        raise DeviceFileError(f"{source}: format: expected {FORMAT!r}, got {fmt!r}")
    for required in ("name", "sensor"):
        if required not in data:
            raise DeviceFileError(f"{source}: {required}: missing (required)")
    device = from_plain(DeviceFile, data, "", source)
    try:
        device.sensor.check_sampling()
    except GyroSimError as exc:
        raise DeviceFileError(f"{source}: sensor: {exc}") from None
    return device


def read_device_file(path: str | Path) -> DeviceFile:
    """Read and validate a device file."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise DeviceFileError(f"{path}: {size} bytes; a device file has at most {MAX_FILE_BYTES}")
        text = path.read_text(encoding="utf-8")
    except DeviceFileError:
        raise
    except UnicodeDecodeError as exc:
        raise DeviceFileError(f"{path}: not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise DeviceFileError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return parse_device_text(text, str(path))


def write_device_file(device: DeviceFile, path: str | Path) -> Path:
    """Write ``device`` to ``path`` (``.yaml``); the text reads back equal."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise DeviceFileError(f"{path}: a device file name ends in .yaml")
    text = device_file_text(device)
    if parse_device_text(text, str(path)) != device:        # the exact round trip, checked
        raise DeviceFileError(f"{path}: the device does not round-trip through YAML")
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise DeviceFileError(f"{path}: cannot write: {exc.strerror or exc}") from None
    return path
