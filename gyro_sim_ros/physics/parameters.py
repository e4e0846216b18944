"""Beam parameters of the cantilever-with-tip-mass gyroscope and the paper's presets.

The beam lies along the sensor axis a1 and bends in a2 (displacement u2, bending
stiffness E*I33) and in a3 (displacement u3, bending stiffness E*I22), as in
Eq. (5) of the paper. ``I22 == I33`` is the paper's symmetric case; ``I22 != I33``
gives the drive/sense frequency split that real gyroscopes use.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from gyro_sim_ros.errors import ParameterError
from gyro_sim_ros.physics.validation import real_scalar


@dataclass(frozen=True)
class BeamParameters:
    """Geometry and material of the beam with its tip mass (SI units).

    Attributes
    ----------
    length_m : float
        Beam length L [m].
    youngs_modulus_pa : float
        Young's modulus E [Pa].
    mass_per_length_kg_m : float
        Beam linear density m [kg/m].
    tip_mass_kg : float
        Concentrated tip mass M_L [kg]; 0 gives the plain cantilever.
    i22_m4 : float
        Second moment of area I22 [m^4]; governs bending in a3 (u3, the drive
        direction of the paper's gyroscope).
    i33_m4 : float
        Second moment of area I33 [m^4]; governs bending in a2 (u2, the sense
        direction).
    """

    length_m: float
    youngs_modulus_pa: float
    mass_per_length_kg_m: float
    tip_mass_kg: float
    i22_m4: float
    i33_m4: float

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name == "tip_mass_kg":
                checked = real_scalar(field.name, value, non_negative=True)
            else:
                checked = real_scalar(field.name, value, positive=True)
            object.__setattr__(self, field.name, checked)

    @property
    def mass_ratio(self) -> float:
        """Tip-to-beam mass ratio r = M_L / (m L) of Eq. (9)."""
        return self.tip_mass_kg / (self.mass_per_length_kg_m * self.length_m)

    @property
    def beam_mass_kg(self) -> float:
        """Distributed beam mass m L [kg]."""
        return self.mass_per_length_kg_m * self.length_m

    @property
    def total_mass_kg(self) -> float:
        """Beam plus tip mass m L + M_L [kg]."""
        return self.beam_mass_kg + self.tip_mass_kg

    def bending_stiffness(self, direction: int) -> float:
        """E*I for bending displacement ``u2`` (direction 2) or ``u3`` (direction 3) [N m^2]."""
        if direction == 2:
            return self.youngs_modulus_pa * self.i33_m4
        if direction == 3:
            return self.youngs_modulus_pa * self.i22_m4
        raise ParameterError(f"direction must be 2 (u2) or 3 (u3), got {direction!r}")

    def frequency_scale_rad_s(self, direction: int) -> float:
        """sqrt(E I / (m L^4)) [rad/s]; a mode's frequency is beta^2 times this (Eq. 11)."""
        ei = self.bending_stiffness(direction)
        return (ei / (self.mass_per_length_kg_m * self.length_m**4)) ** 0.5

    def replace(self, **changes: float) -> "BeamParameters":
        """Return a copy with the given fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


#: Table 1 of the paper: the 1 m beam compared with the rigid rotor (Section 4).
TABLE1 = BeamParameters(
    length_m=1.0,
    youngs_modulus_pa=160e9,
    mass_per_length_kg_m=0.23,
    tip_mass_kg=0.23,
    i22_m4=8.33e-10,
    i33_m4=8.33e-10,
)

#: Table 3 of the paper: the 400 um microgyroscope (Section 5).
TABLE3 = BeamParameters(
    length_m=400e-6,
    youngs_modulus_pa=160e9,
    mass_per_length_kg_m=1.803e-8,
    tip_mass_kg=7.2128e-12,
    i22_m4=5.1221e-24,
    i33_m4=5.1221e-24,
)

PRESETS: dict[str, BeamParameters] = {"table1": TABLE1, "table3": TABLE3}


def preset(name: str) -> BeamParameters:
    """Return the named preset (``table1`` or ``table3``)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError(f"unknown preset {name!r}; choose one of {sorted(PRESETS)}") from None
