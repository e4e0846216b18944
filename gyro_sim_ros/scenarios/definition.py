"""Scenario files: YAML → checked definition → :class:`~gyro_sim_ros.scenarios.scenario.Scenario`.

One YAML mapping per file (docs/SCENARIOS.md has the format and examples)::

    name: yaw_at_speed            # optional, default: the file name without .yaml
    domain: automotive            # automotive | aerospace
    description: ...
    duration_s: 10.0              # 0 < duration_s <= 3600
    seed: 0                       # optional: base seed of the random terms
    initial_attitude: {roll_rad: 0.0, pitch_rad: 0.0, yaw_rad: 0.0}   # optional
    angular_velocity:             # body frame [rad/s]; each axis a list of terms
      z: [{kind: ramp, amplitude: 0.5, start_s: 0.5, width_s: 1.0}]
    linear_velocity:              # body frame [m/s]
      x: [{kind: constant, value: 20.0}]
    coning: {half_angle_rad: 0.02, frequency_hz: 5.0, ramp_s: 0.4}    # optional
    cross_axis:                   # what each gyro axis sees, and how large
      - {gyro_axis: z, term: omega_x_V, note: ...}

Every error is an :class:`~gyro_sim_ros.errors.InputError` whose message names the
file, the key (``angular_velocity.z[0].width_s``) and the reason.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.motion_input.frames import quaternion_from_rpy
from gyro_sim_ros.scenarios.primitives import ENVELOPE_KINDS, Coning, Term, sum_terms
from gyro_sim_ros.scenarios.scenario import DOMAINS, MAX_DURATION_S, Scenario
from gyro_sim_ros.scenarios.vibration import MAX_TONES, RandomVibration

AXES = ("x", "y", "z")
CROSS_AXIS_TERMS = ("omega_x_V", "V_dot", "omega_dot", "g")
"""The cross-axis inputs a note may name: omega x V, dV/dt, d omega/dt, gravity."""
MAX_FREQUENCY_HZ = 1.0e4
"""Highest frequency a sinusoid, random term or coning may have [Hz]."""
MAX_MAGNITUDE = 1.0e6
"""Largest |amplitude|, |value|, |slope| and rms of a term (rad/s, m/s or their rates): far
beyond any vehicle and gyro_node's rejection limits (so a file can still test those), small
enough that the squares and products of the sampling and attitude integration stay finite."""
MAX_PSD = MAX_MAGNITUDE ** 2
"""Largest PSD breakpoint value [unit^2/Hz]: keeps the tone amplitudes' squares finite."""
MAX_SEED = 2**63 - 1

_REQUIRED, _OPTIONAL = True, False


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e-3`` as a number (YAML 1.2) rather than a string."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"""),
    list("-+0123456789"))
# kind -> {parameter: (required, kind of number)}; "real", "magnitude" (|x| <= MAX_MAGNITUDE),
# "positive", "frequency"
_TERM_PARAMS = {
    "constant": {"value": (_REQUIRED, "magnitude")},
    "ramp": {"amplitude": (_REQUIRED, "magnitude"), "start_s": (_REQUIRED, "real"),
             "width_s": (_REQUIRED, "positive")},
    "ramp_integral": {"slope": (_REQUIRED, "magnitude"), "start_s": (_REQUIRED, "real"),
                      "width_s": (_REQUIRED, "positive")},
    "window": {"amplitude": (_REQUIRED, "magnitude"), "start_s": (_REQUIRED, "real"),
               "end_s": (_REQUIRED, "real"), "edge_s": (_REQUIRED, "positive")},
    "pulse": {"amplitude": (_REQUIRED, "magnitude"), "start_s": (_REQUIRED, "real"),
              "width_s": (_REQUIRED, "positive")},
    "sine": {"amplitude": (_REQUIRED, "magnitude"), "frequency_hz": (_REQUIRED, "frequency"),
             "phase_rad": (_OPTIONAL, "real")},
    "cosine": {"amplitude": (_REQUIRED, "magnitude"), "frequency_hz": (_REQUIRED, "frequency"),
               "phase_rad": (_OPTIONAL, "real")},
    "random": {},      # psd, seed, tones, of: checked by _random
}
_TOP_KEYS = ("name", "domain", "description", "duration_s", "seed", "initial_attitude",
             "angular_velocity", "linear_velocity", "coning", "cross_axis")


@dataclass(frozen=True)
class _Where:
    """The file and key path an error is about."""

    file: str
    key: str = ""

    def at(self, key: object) -> _Where:
        if isinstance(key, int):
            return _Where(self.file, f"{self.key}[{key}]")
        return _Where(self.file, f"{self.key}.{key}" if self.key else str(key))

    def error(self, reason: str) -> InputError:
        return InputError(f"{self.file}: {self.key or '(top level)'}: {reason}")


def _mapping(where: _Where, value: object, allowed: tuple[str, ...],
             required: tuple[str, ...] = ()) -> dict:
    if not isinstance(value, dict):
        raise where.error(f"must be a mapping, got {type(value).__name__}")
    for key in value:
        if key not in allowed:
            raise where.at(key).error(f"unknown key; allowed: {', '.join(allowed)}")
    for key in required:
        if key not in value:
            raise where.at(key).error("missing (required)")
    return value


def _number(where: _Where, value: object, check: str = "real") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(f"must be a number, got {type(value).__name__} {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise where.error(f"must be finite, got {value!r}")
    if check == "magnitude" and not abs(number) <= MAX_MAGNITUDE:
        raise where.error(f"must have |x| <= {MAX_MAGNITUDE:g}, got {value!r}")
    if check == "positive" and not number > 0.0:
        raise where.error(f"must be > 0, got {value!r}")
    if check == "frequency" and not 0.0 <= number <= MAX_FREQUENCY_HZ:
        raise where.error(f"must be in [0, {MAX_FREQUENCY_HZ:g}] Hz, got {value!r}")
    return number


def _integer(where: _Where, value: object, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise where.error(f"must be an integer, got {type(value).__name__} {value!r}")
    if not lo <= value <= hi:
        raise where.error(f"must be in [{lo}, {hi}], got {value!r}")
    return value


def _string(where: _Where, value: object, choices: tuple[str, ...] | None = None) -> str:
    if not isinstance(value, str) or not value.strip():
        raise where.error(f"must be a non-empty string, got {value!r}")
    if choices is not None and value not in choices:
        raise where.error(f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def _psd(where: _Where, value: object) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, list) or len(value) < 2:
        raise where.error("must be a list of at least two [frequency_hz, psd] pairs")
    points = []
    for i, pair in enumerate(value):
        at = where.at(i)
        if not isinstance(pair, list) or len(pair) != 2:
            raise at.error(f"must be a [frequency_hz, psd] pair, got {pair!r}")
        f = _number(at, pair[0], "positive")
        if f > MAX_FREQUENCY_HZ:
            raise at.error(f"frequency must be <= {MAX_FREQUENCY_HZ:g} Hz, got {f!r}")
        s = _number(at, pair[1])
        if s < 0.0:
            raise at.error(f"psd must be >= 0, got {s!r}")
        if s > MAX_PSD:
            raise at.error(f"psd must be <= {MAX_PSD:g}, got {s!r}")
        if points and f <= points[-1][0]:
            raise at.error(f"frequencies must increase, got {f!r} after {points[-1][0]!r}")
        points.append((f, s))
    if all(s == 0.0 for _, s in points):
        raise where.error("psd is zero everywhere")
    return tuple(points)


def _random(where: _Where, data: dict, base_seed: int) -> dict:
    _mapping(where, data, ("kind", "psd", "seed", "tones", "of", "envelope"), ("psd",))
    seed = _integer(where.at("seed"), data.get("seed", 0), 0, MAX_SEED)
    resolved = {"psd": [list(p) for p in _psd(where.at("psd"), data["psd"])], "seed": seed,
                "tones": _integer(where.at("tones"), data.get("tones", 256), 1, MAX_TONES),
                "of": _string(where.at("of"), data.get("of", "value"), ("value", "derivative"))}
    signal = RandomVibration(tuple(tuple(p) for p in resolved["psd"]),
                             seed=(base_seed + seed) % (MAX_SEED + 1),
                             tones=resolved["tones"], of=resolved["of"])
    if not signal.rms <= MAX_MAGNITUDE:
        raise where.at("psd").error(f"gives an rms of {signal.rms:.3g}; it must be <= {MAX_MAGNITUDE:g}")
    return {**resolved, "signal": signal}


def _term(where: _Where, data: object, base_seed: int, envelope: bool = False) -> Term:
    if not isinstance(data, dict):
        raise where.error(f"a term must be a mapping with a 'kind', got {data!r}")
    kinds = ENVELOPE_KINDS if envelope else tuple(_TERM_PARAMS)
    kind = _string(where.at("kind"), data.get("kind"), kinds)
    if kind == "random":
        params = _random(where, data, base_seed)
    else:
        spec = dict(_TERM_PARAMS[kind])
        if envelope:
            spec["amplitude"] = (_OPTIONAL, "real")
        allowed = ("kind", *spec) + (() if envelope else ("envelope",))
        _mapping(where, data, allowed, tuple(k for k, (req, _) in spec.items() if req))
        params = {key: _number(where.at(key), data[key], check)
                  for key, (_, check) in spec.items() if key in data}
        if kind in ("sine", "cosine"):
            params.setdefault("phase_rad", 0.0)
        if envelope:
            params.setdefault("amplitude", 1.0)
            if params["amplitude"] != 1.0:
                raise where.at("amplitude").error("an envelope has height 1")
        if kind == "window" and not params["end_s"] - params["start_s"] >= 2.0 * params["edge_s"]:
            raise where.error("window needs end_s - start_s >= 2 edge_s")
    inner = data.get("envelope")
    wrapped = None if inner is None else _term(where.at("envelope"), inner, base_seed, True)
    return Term(kind, params, wrapped)


def _axes(where: _Where, data: object, base_seed: int) -> dict[str, tuple[Term, ...]]:
    _mapping(where, data, AXES)
    out = {}
    for axis in AXES:
        terms = data.get(axis, [])
        if not isinstance(terms, list):
            raise where.at(axis).error(f"must be a list of terms, got {terms!r}")
        out[axis] = tuple(_term(where.at(axis).at(i), term, base_seed)
                          for i, term in enumerate(terms))
    return out


def _attitude(where: _Where, data: object) -> tuple[float, float, float, float]:
    keys = ("roll_rad", "pitch_rad", "yaw_rad")
    _mapping(where, data, keys)
    roll, pitch, yaw = (_number(where.at(k), data.get(k, 0.0)) for k in keys)
    for key, angle, limit in (("roll_rad", roll, math.pi), ("pitch_rad", pitch, math.pi / 2),
                              ("yaw_rad", yaw, math.pi)):
        if abs(angle) > limit:
            raise where.at(key).error(f"must be in [-{limit:.6g}, {limit:.6g}] rad, got {angle!r}")
    return quaternion_from_rpy(roll, pitch, yaw)


def _coning(where: _Where, data: object) -> Coning:
    keys = ("half_angle_rad", "frequency_hz", "ramp_s")
    _mapping(where, data, keys, keys)
    beta = _number(where.at("half_angle_rad"), data["half_angle_rad"], "positive")
    if beta >= math.pi / 2:
        raise where.at("half_angle_rad").error(f"must be < pi/2, got {beta!r}")
    freq = _number(where.at("frequency_hz"), data["frequency_hz"], "frequency")
    return Coning(beta, freq, _number(where.at("ramp_s"), data["ramp_s"], "positive"))


def _cross_axis(where: _Where, data: object) -> tuple[dict, ...]:
    if not isinstance(data, list):
        raise where.error(f"must be a list of notes, got {data!r}")
    notes = []
    for i, note in enumerate(data):
        at = where.at(i)
        _mapping(at, note, ("gyro_axis", "term", "note"), ("gyro_axis", "term", "note"))
        notes.append({"gyro_axis": _string(at.at("gyro_axis"), note["gyro_axis"], AXES),
                      "term": _string(at.at("term"), note["term"], CROSS_AXIS_TERMS),
                      "note": _string(at.at("note"), note["note"])})
    return tuple(notes)


def _profile(omega: dict, velocity: dict, coning: Coning | None):
    """Return the profile t -> (omega, V) of the checked terms."""
    def profile(t):
        w = tuple(sum_terms(omega[a], t) for a in AXES)
        if coning is not None:
            w = tuple(c if not terms else c + s
                      for c, s, terms in zip(coning(t), w, (omega[a] for a in AXES), strict=True))
        return w, tuple(sum_terms(velocity[a], t) for a in AXES)
    return profile


def _term_dict(term: Term) -> dict:
    out = {"kind": term.kind, **{k: v for k, v in term.params.items() if k != "signal"}}
    if term.envelope is not None:
        out["envelope"] = _term_dict(term.envelope)
    return out


def _resolved(data: dict, name: str, seed: int, terms: dict[str, dict]) -> dict:
    """Return the definition as ``scenario show`` prints it (checked, defaults filled in)."""
    out = {"name": name, **{k: data[k] for k in _TOP_KEYS[1:] if k in data}, "seed": seed}
    out.setdefault("initial_attitude", {"roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0})
    for group, axes in terms.items():
        out[group] = {axis: [_term_dict(t) for t in axes[axis]] for axis in AXES if axes[axis]}
    return out


def scenario_from_mapping(data: object, source: str, default_name: str,
                          seed: int | None = None) -> Scenario:
    """Build a :class:`Scenario` from a parsed YAML mapping (``source`` names it in errors).

    ``seed`` (if given) replaces the file's ``seed``: the base every random term's own
    seed is added to.
    """
    where = _Where(source)
    _mapping(where, data, _TOP_KEYS, ("domain", "description", "duration_s"))
    name = _string(where.at("name"), data.get("name", default_name))
    domain = _string(where.at("domain"), data["domain"], DOMAINS)
    description = _string(where.at("description"), data["description"])
    duration = _number(where.at("duration_s"), data["duration_s"], "positive")
    if duration > MAX_DURATION_S:
        raise where.at("duration_s").error(f"must be <= {MAX_DURATION_S:g} s, got {duration!r}")
    base_seed = _integer(where.at("seed"), data.get("seed", 0) if seed is None else seed,
                         0, MAX_SEED)
    omega = _axes(where.at("angular_velocity"), data.get("angular_velocity", {}), base_seed)
    velocity = _axes(where.at("linear_velocity"), data.get("linear_velocity", {}), base_seed)
    coning = None if "coning" not in data else _coning(where.at("coning"), data["coning"])
    orientation = (0.0, 0.0, 0.0, 1.0)
    if "initial_attitude" in data:
        orientation = _attitude(where.at("initial_attitude"), data["initial_attitude"])
    notes = _cross_axis(where.at("cross_axis"), data.get("cross_axis", []))
    return Scenario(name, domain, description, duration, _profile(omega, velocity, coning),
                    initial_orientation=orientation, cross_axis=notes, source=source,
                    definition=_resolved(data, name, base_seed,
                                                {"angular_velocity": omega,
                                                 "linear_velocity": velocity}))


def load_scenario_file(path: str | Path, seed: int | None = None) -> Scenario:
    """Load the scenario in the YAML file ``path``.

    Raises
    ------
    InputError
        The file is missing or unreadable, not YAML, or not a valid scenario (the
        message names the file, the key and the reason).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the scenario file: {exc}") from None
    try:
        data = yaml.load(text, Loader=_Loader)   # _Loader is a SafeLoader
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = "(top level)" if mark is None else f"line {mark.line + 1}, column {mark.column + 1}"
        problem = getattr(exc, "problem", None) or str(exc)
        raise InputError(f"{path}: {where}: not valid YAML: {problem}") from None
    return scenario_from_mapping(data, str(path), path.stem, seed)


__all__ = ["AXES", "CROSS_AXIS_TERMS", "MAX_FREQUENCY_HZ", "MAX_MAGNITUDE", "load_scenario_file",
           "scenario_from_mapping"]
