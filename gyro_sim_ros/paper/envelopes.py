"""Motion envelopes of the error budget: what an automotive and an aerospace gyro sees.

Components are those of the x-axis gyro's beam frame (a1 = x along the beam, the sensing
axis; a2 = y the sense bending direction; a3 = z the drive direction), which for the
triad's beam 0 is the IMU frame. Each value is the magnitude a source is applied with.

``automotive``: a yaw-rate gyro (beam vertical, a3 forward, a2 lateral) in a passenger car
driven hard: 1 rad/s (57 deg/s) yaw, 0.5 rad/s roll/pitch, 5 rad/s^2 yaw acceleration,
50 m/s (180 km/h) forward (V3), 1 m/s vertical (V1), 10 m/s^2 lateral, a 1 cm lever arm.
The paper's Section 5.6 automotive term V3 x w1 is then the turn's centripetal 50 m/s^2.
``aerospace``: a roll-rate gyro along the body axis of a manoeuvring aircraft (a1 forward):
3 rad/s (172 deg/s) roll, 1 rad/s pitch/yaw, 20 rad/s^2, 250 m/s airspeed (V1), 10 m/s
sideslip/vertical (V3), 50 m/s^2 (5 g) normal acceleration, a 5 cm lever arm; V1 x w3 =
250 m/s^2, the paper's aerospace term.
A FILE is JSON or YAML with the same keys (missing keys take the automotive value).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path

from gyro_sim_ros.errors import InputError, parse_problem
from gyro_sim_ros.physics.motion import STANDARD_GRAVITY_M_S2


@dataclass(frozen=True)
class Envelope:
    """Magnitudes of the budget's inputs (beam frame of the x gyro, SI)."""

    name: str
    description: str
    rate_rad_s: float                  # omega1, the measured rate
    cross_rate_rad_s: float            # omega2 = omega3
    angular_acceleration_rad_s2: float  # omega1'
    axial_speed_m_s: float             # V1
    transverse_speed_m_s: float        # V3
    acceleration_m_s2: float           # dV2/dt (lateral)
    gravity_m_s2: float = STANDARD_GRAVITY_M_S2
    lever_arm_m: float = 0.01

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self)[2:]:
            value = getattr(self, field.name)
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not (0.0 <= value < 1e6):
                raise InputError(f"envelope {field.name} must be a number in [0, 1e6), got {value!r}")
            object.__setattr__(self, field.name, float(value))


ENVELOPES = {
    "automotive": Envelope("automotive", "passenger car, yaw gyro (a3 forward)", 1.0, 0.5, 5.0, 1.0, 50.0, 10.0,
                           STANDARD_GRAVITY_M_S2, 0.01),
    "aerospace": Envelope("aerospace", "manoeuvring aircraft, roll gyro (a1 forward)", 3.0, 1.0, 20.0, 250.0, 10.0,
                          50.0, STANDARD_GRAVITY_M_S2, 0.05),
}


def load_envelope(spec: str) -> Envelope:
    """Return a built-in envelope by name, or one read from a JSON/YAML file."""
    if spec in ENVELOPES:
        return ENVELOPES[spec]
    path = Path(spec)
    if not path.is_file():
        raise InputError(f"--envelope {spec!r}: not {' or '.join(ENVELOPES)} and not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--envelope {spec}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    try:
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml
            data = yaml.safe_load(text)
        else:
            data = json.loads(text)
    except Exception as exc:      # noqa: BLE001 - any parse error is the user's file
        raise InputError(f"--envelope {spec}: cannot parse: {parse_problem(exc)}") from None
    if not isinstance(data, dict):
        raise InputError(f"--envelope {spec}: expected a mapping of envelope keys")
    keys = {f.name for f in dataclasses.fields(Envelope)}
    unknown = sorted(set(data) - keys)
    if unknown:
        raise InputError(f"--envelope {spec}: unknown keys {unknown}; allowed {sorted(keys)}")
    values = dataclasses.asdict(ENVELOPES["automotive"])
    values.update({"name": path.stem, "description": f"from {path.name}"})
    values.update(data)
    return Envelope(**values)
