"""Fabrication tolerances as data: the YAML format, its loader and its validation.

A tolerance file lists, per physical parameter of :class:`~gyro_sim_ros.sensor.config.SensorConfig`
(named by its attribute path, e.g. ``device.beam.i22_m4``), a distribution about the
nominal device's value, and the correlations that the physics ties between them
(docs/POPULATIONS.md)::

    name: surface_micromachined
    description: ...
    parameters:
      device.beam.i22_m4: {distribution: normal, relative: 0.080}
      device.beam.length_m: {distribution: uniform, absolute: 0.2e-6}
      mounting.misalignment_rad: {distribution: normal, absolute: 3.0e-3}
    correlations:
      - [device.beam.i22_m4, device.beam.mass_per_length_kg_m, 0.87]

``normal`` takes the standard deviation, ``uniform`` the half-width, either ``relative``
(to the nominal value) or ``absolute`` (in the parameter's SI unit). Correlations are
those of the underlying standard normals (a Gaussian copula); for two normals that is
the Pearson correlation of the values.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from gyro_sim_ros.errors import InputError, parse_problem
from gyro_sim_ros.sensor.config import SensorConfig

DISTRIBUTIONS = ("normal", "uniform")
#: The per-beam mounting misalignment (3x3 rotation vectors): one independent draw per element.
MISALIGNMENT = "mounting.misalignment_rad"
#: I33 is not a free field of the device (DeviceConfig sets it from the split); a
#: tolerance on it is applied through ``i33_over_i22`` (:mod:`~gyro_sim_ros.population.sampling`).
I33 = "device.beam.i33_m4"
#: Largest relative standard deviation / half-width: keeps a sampled value positive
#: beyond 5 sigma and the linear tolerance model meaningful.
MAX_RELATIVE = 0.2
#: Largest absolute width of ``mounting.misalignment_rad`` [rad], per rotation-vector element:
#: 50 mrad (2.9 deg) is ~17x the default set's die-attach 3 mrad and a ~5 % cross-axis
#: sensitivity at 1 sigma, beyond any datasheet; a wider spread is another mounting, not a
#: misalignment.
MAX_MISALIGNMENT_RAD = 0.05
#: Fields that may be zero or negative (a split below the drive, a stiffening spring): their
#: absolute width is bounded by the physical scale they act against, not by their nominal.
SPLIT = "device.frequency_split_hz"
SPRINGS = ("device.drive_spring_n_per_m", "device.sense_spring_n_per_m")
_SECTIONS = ("device", "drive", "electronics", "noise", "mounting")


@dataclass(frozen=True)
class Tolerance:
    """One parameter's distribution about its nominal value.

    Attributes
    ----------
    path : str
        Attribute path in :class:`SensorConfig` (``device.beam.length_m``).
    distribution : str
        ``"normal"`` (``width`` = standard deviation) or ``"uniform"`` (``width`` = half-width).
    width : float
        Standard deviation or half-width, relative (dimensionless) or absolute (SI).
    relative : bool
        True: ``width`` is a fraction of the nominal value.
    """

    path: str
    distribution: str
    width: float
    relative: bool

    def value(self, nominal: float, z: np.ndarray | float) -> np.ndarray | float:
        """Return the parameter's value for the standard normal draw(s) ``z``.

        Uniform values come from the normal draw through its CDF, u = Phi(z), so that
        correlations act on both kinds alike (a Gaussian copula).
        """
        if self.distribution == "normal":
            offset = self.width * np.asarray(z)
        else:
            phi = 0.5 * (1.0 + _erf(np.asarray(z) / math.sqrt(2.0)))
            offset = self.width * (2.0 * phi - 1.0)
        scale = nominal if self.relative else 1.0
        result = nominal + scale * offset
        return float(result) if np.ndim(result) == 0 else result

    def standard_deviation(self, nominal: float) -> float:
        """Return the standard deviation of the value [SI]: width for normal, width/sqrt(3) for uniform."""
        sigma = self.width if self.distribution == "normal" else self.width / math.sqrt(3.0)
        return sigma * (abs(nominal) if self.relative else 1.0)


@dataclass(frozen=True)
class ToleranceSet:
    """A validated tolerance file: the scalar parameters, the misalignment, the correlations.

    Attributes
    ----------
    name, description : str
        From the file.
    scalars : tuple of Tolerance
        The scalar parameters, in file order (the order of the random draws).
    misalignment : Tolerance or None
        Applied to each of the 9 misalignment elements independently.
    correlation : numpy.ndarray
        Correlation matrix of the scalars' standard normals (symmetric, positive definite).
    """

    name: str
    description: str
    scalars: tuple[Tolerance, ...]
    misalignment: Tolerance | None
    correlation: np.ndarray

    @property
    def paths(self) -> tuple[str, ...]:
        """Return the scalar parameter paths, in draw order."""
        return tuple(t.path for t in self.scalars)

    def cholesky(self) -> np.ndarray:
        """Lower Cholesky factor of :attr:`correlation` (z = L n for independent normals n)."""
        return np.linalg.cholesky(self.correlation)


def _erf(x: np.ndarray) -> np.ndarray:
    from scipy.special import erf
    return erf(x)


@functools.lru_cache(maxsize=256)
def nominal_value(config: SensorConfig, path: str) -> float:
    """Return the nominal value of a scalar parameter path of ``config`` (I33: the simulated one)."""
    if path == I33:
        return float(config.device.params.i33_m4)
    obj: object = config
    for part in path.split("."):
        obj = getattr(obj, part)
    return obj  # type: ignore[return-value]


def _check_path(path: str, config: SensorConfig) -> None:
    parts = path.split(".")
    if parts[0] not in _SECTIONS or len(parts) < 2:
        raise InputError(f"tolerance parameter {path!r}: must start with one of {', '.join(_SECTIONS)}")
    if path == MISALIGNMENT:
        return
    obj: object = config
    for part in parts:
        names = [f.name for f in dataclasses.fields(obj)] if dataclasses.is_dataclass(obj) else []
        if part not in names:
            raise InputError(f"tolerance parameter {path!r}: {type(obj).__name__} has no field {part!r}"
                             + (f" (fields: {', '.join(names)})" if names else ""))
        obj = getattr(obj, part)
    if isinstance(obj, bool) or not isinstance(obj, (int, float)):
        raise InputError(f"tolerance parameter {path!r}: nominal value {obj!r} is not a number "
                         "(only numeric fields take a tolerance)")
    if isinstance(obj, int):
        raise InputError(f"tolerance parameter {path!r} is an integer field; only real-valued fields vary")


def _parse_tolerance(path: str, entry: object, config: SensorConfig) -> Tolerance:
    where = f"tolerance parameter {path!r}"
    if not isinstance(entry, dict):
        raise InputError(f"{where}: expected a mapping {{distribution: ..., relative|absolute: ...}}, "
                         f"got {entry!r}")
    unknown = set(entry) - {"distribution", "relative", "absolute", "source"}
    if unknown:
        raise InputError(f"{where}: unknown keys {sorted(unknown)} "
                         "(allowed: distribution, relative, absolute, source)")
    distribution = entry.get("distribution")
    if distribution not in DISTRIBUTIONS:
        raise InputError(f"{where}: distribution must be one of {DISTRIBUTIONS}, got {distribution!r}")
    if ("relative" in entry) == ("absolute" in entry):
        raise InputError(f"{where}: give exactly one of 'relative' or 'absolute'")
    relative = "relative" in entry
    width = entry["relative" if relative else "absolute"]
    if isinstance(width, bool) or not isinstance(width, (int, float)) or not math.isfinite(width) \
            or width < 0:
        raise InputError(f"{where}: width must be a finite number >= 0, got {width!r}")
    if relative and width > MAX_RELATIVE:
        raise InputError(f"{where}: relative width {width} > {MAX_RELATIVE} (the linear tolerance "
                         "model would allow non-physical values)")
    if relative and path != MISALIGNMENT and nominal_value(config, path) == 0:
        raise InputError(f"{where}: nominal value is 0, give an 'absolute' width")
    if relative and path == MISALIGNMENT:
        raise InputError(f"{where}: the nominal misalignment is 0, give an 'absolute' width [rad]")
    if not relative:
        _check_absolute_width(where, path, float(width), config)
    return Tolerance(path, distribution, float(width), relative)


def absolute_bound(path: str, config: SensorConfig) -> tuple[float, str]:
    """Return the largest absolute width of ``path`` [SI] and the physical reason for it.

    Every other real field is a positive magnitude (a length, a modulus, a Q, a bandwidth,
    a noise density): its absolute width is held to what a relative one may be,
    :data:`MAX_RELATIVE` of the nominal, so that a sampled value stays positive (beyond 5
    sigma) and the linear model meaningful.
    """
    if path == MISALIGNMENT:
        return MAX_MISALIGNMENT_RAD, "a misalignment is a small rotation of the die"
    if path == SPLIT:
        f_drive_hz = config.device.drive_design_frequency_rad_s / (2.0 * math.pi)
        return (MAX_RELATIVE * f_drive_hz,
                f"{MAX_RELATIVE} x the drive frequency {f_drive_hz:.4g} Hz: I33 = I22 (1 + split/f_drive)^2")
    if path in SPRINGS:
        m_eff, _ = config.device.modal_tip()
        stiffness = m_eff * config.device.drive_design_frequency_rad_s ** 2
        return (MAX_RELATIVE * stiffness,
                f"{MAX_RELATIVE} x the first mode's tip stiffness {stiffness:.4g} N/m, which a spring "
                "that large would cancel")
    nominal = abs(float(nominal_value(config, path)))
    if nominal == 0:
        return 0.0, "nominal value is 0 and the field cannot be negative: a width about 0 makes negative values"
    return (MAX_RELATIVE * nominal,
            f"{MAX_RELATIVE} x the nominal {nominal:.4g}: the field is a positive magnitude, a wider "
            "spread makes non-positive values")


def _check_absolute_width(where: str, path: str, width: float, config: SensorConfig) -> None:
    bound, reason = absolute_bound(path, config)
    if width > bound:
        raise InputError(f"{where}: absolute width {width:.4g} > {bound:.4g} ({reason})")


def _correlation_matrix(entries: object, paths: tuple[str, ...]) -> np.ndarray:
    matrix = np.eye(len(paths))
    if entries is None:
        return matrix
    if not isinstance(entries, list):
        raise InputError("tolerances 'correlations' must be a list of [parameter, parameter, rho]")
    seen = set()
    for entry in entries:
        if not (isinstance(entry, list) and len(entry) == 3):
            raise InputError(f"correlation {entry!r}: expected [parameter, parameter, rho]")
        a, b, rho = entry
        for name in (a, b):
            if name not in paths:
                raise InputError(f"correlation {entry!r}: {name!r} is not a scalar parameter of this file")
        if a == b:
            raise InputError(f"correlation {entry!r}: a parameter with itself")
        if isinstance(rho, bool) or not isinstance(rho, (int, float)) or not -1 < rho < 1:
            raise InputError(f"correlation {entry!r}: rho must be a number in (-1, 1)")
        key = frozenset((a, b))
        if key in seen:
            raise InputError(f"correlation {entry!r}: pair given twice")
        seen.add(key)
        i, j = paths.index(a), paths.index(b)
        matrix[i, j] = matrix[j, i] = float(rho)
    eigenvalues = np.linalg.eigvalsh(matrix)
    if eigenvalues.min() <= 1e-9:
        raise InputError("tolerance correlations are not a valid correlation matrix (not positive "
                         f"definite: smallest eigenvalue {eigenvalues.min():.3g}); they contradict "
                         "each other")
    return matrix


def parse_tolerances(data: object, config: SensorConfig | None = None) -> ToleranceSet:
    """Validate a parsed tolerance document against ``config`` (default: the table3 device).

    Raises
    ------
    InputError
        Naming the offending parameter / key.
    """
    config = config or SensorConfig()
    if not isinstance(data, dict):
        raise InputError("a tolerance file must be a mapping with 'parameters' (and optional "
                         "'name', 'description', 'correlations')")
    unknown = set(data) - {"name", "description", "parameters", "correlations", "sources"}
    if unknown:
        raise InputError(f"tolerance file: unknown keys {sorted(unknown)}")
    parameters = data.get("parameters")
    if not isinstance(parameters, dict) or not parameters:
        raise InputError("tolerance file: 'parameters' must be a non-empty mapping")
    scalars, misalignment = [], None
    for path, entry in parameters.items():
        if not isinstance(path, str):
            raise InputError(f"tolerance parameter {path!r}: the name must be a string")
        _check_path(path, config)
        tolerance = _parse_tolerance(path, entry, config)
        if path == MISALIGNMENT:
            misalignment = tolerance
        else:
            scalars.append(tolerance)
    paths = tuple(t.path for t in scalars)
    if I33 in paths and ("device.frequency_split_hz" in paths or "device.i33_over_i22" in paths):
        raise InputError(f"tolerance file: {I33!r} and the split (frequency_split_hz / i33_over_i22) "
                         "both set I33; give one")
    correlation = _correlation_matrix(data.get("correlations"), paths)
    return ToleranceSet(str(data.get("name", "")), str(data.get("description", "")).strip(),
                        tuple(scalars), misalignment, correlation)


def tolerance_dir() -> Path:
    """Return the folder of the built-in tolerance files (``shared_files.config_directory``)."""
    from gyro_sim_ros.shared_files import config_directory
    return config_directory("tolerances")


def load_tolerances(name_or_path: str | Path, config: SensorConfig | None = None) -> ToleranceSet:
    """Load a tolerance file: a path, or the name of a built-in set (``surface_micromachined``)."""
    path = Path(name_or_path)
    if not path.suffix:
        path = tolerance_dir() / f"{name_or_path}.yaml"
        if not path.is_file():
            known = sorted(p.stem for p in tolerance_dir().glob("*.yaml"))
            raise InputError(f"unknown tolerance set {name_or_path!r}; built-in: {', '.join(known)} "
                             "(or give a .yaml path)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"cannot read tolerance file {path}: "
                         f"{getattr(error, 'strerror', None) or parse_problem(error)}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise InputError(f"tolerance file {path} is not valid YAML: {parse_problem(error)}") from None
    try:
        return parse_tolerances(data, config)
    except InputError as error:
        raise InputError(f"{path}: {error}") from None
