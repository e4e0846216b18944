"""``gyro-sim frequency | modes | simulate``: the physics core from the command line.

The solvers (scipy) are imported by the handlers, not here: building the parser stays light.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

import numpy as np

from gyro_sim_ros.cli.arguments import add_beam_preset, finite_float, number, parse_range, positive_int
from gyro_sim_ros.errors import GyroSimError
from gyro_sim_ros.physics.frequency import MODELS
from gyro_sim_ros.physics.parameters import preset

if TYPE_CHECKING:
    from gyro_sim_ros.physics.forces import HarmonicDrive
    from gyro_sim_ros.physics.motion import BaseMotion

MAX_SAMPLES = 10_000_000
"""Most output samples ``simulate`` writes (--periods x --samples-per-period)."""
MAX_MODES = 50
"""Most assumed modes ``modes`` and ``simulate`` take: the 50th is ~1e4 x the first frequency, far
above any drive, and both commands still answer in seconds (``modes`` 100000 asked for 11 TiB)."""


def mode_count(text: str) -> int:
    """Parse a number of modes: an integer in [1, MAX_MODES] (an argparse type)."""
    return number(text, int, lambda v: 1 <= v <= MAX_MODES, f"an integer in [1, {MAX_MODES}]")


# --------------------------------------------------------------------------- #
# frequency
# --------------------------------------------------------------------------- #
def cmd_frequency(args: argparse.Namespace) -> int:
    """CSV omega1,lower,upper [rad/s] of the chosen closed-form model."""
    from gyro_sim_ros.physics.frequency import closed_form_frequencies
    params = preset(args.preset)
    lower, upper = closed_form_frequencies(params, args.omega1, args.model, args.mode)
    print("omega1,lower,upper")
    for w1, lo, hi in zip(args.omega1, lower, upper, strict=True):
        print(f"{w1:.12g},{lo:.12g},{hi:.12g}")
    return 0


def _register_frequency(subparsers: argparse._SubParsersAction) -> None:
    freq = subparsers.add_parser(
        "frequency", help="closed-form frequencies vs omega1 (CSV, rad/s)",
        description="Frequencies of the first bending mode pair versus the base "
                    "rotation omega1 about the beam axis: CSV omega1,lower,upper [rad/s].")
    add_beam_preset(freq)
    freq.add_argument("--omega1", type=parse_range, default=parse_range("0:100:5"),
                      help="start:stop:step (stop included), a,b,c or one value [rad/s]; default 0:100:5")
    freq.add_argument("--model", choices=MODELS, default="paper",
                      help="paper: Eq. (11); complete: with the centrifugal term; rotor: Eqs. (12)-(13)")
    freq.add_argument("--mode", type=positive_int, default=1, help="mode number k (default 1)")
    freq.set_defaults(handler=cmd_frequency)


# --------------------------------------------------------------------------- #
# modes
# --------------------------------------------------------------------------- #
def _modal_integrals(params, basis) -> dict:
    return {
        "beam_mass_kg": basis.beam_mass.tolist(),
        "mass_kg": basis.mass.tolist(),
        "stiffness_u2_n_per_m": basis.stiffness(params, 2).tolist(),
        "stiffness_u3_n_per_m": basis.stiffness(params, 3).tolist(),
        "beam_first_moment_kg": basis.beam_first_moment.tolist(),
        "beam_second_moment_kg_m": basis.beam_second_moment.tolist(),
        "first_moment_kg": basis.first_moment.tolist(),
        "second_moment_kg_m": basis.second_moment.tolist(),
        "tip_shape": basis.tip_shape.tolist(),
    }


def cmd_modes(args: argparse.Namespace) -> int:
    """JSON with the Eq. (10) roots, natural frequencies and modal integrals."""
    from gyro_sim_ros.physics.modes import eigenvalue_roots, exact_basis, natural_frequencies_rad_s
    params = preset(args.preset)
    basis = exact_basis(params, args.modes)
    report = {
        "preset": args.preset,
        "mass_ratio": params.mass_ratio,
        "normalisation": "int m phi_i phi_j dx + M_L phi_i(L) phi_j(L) = delta_ij (m L + M_L)",
        "beta": eigenvalue_roots(params.mass_ratio, args.modes).tolist(),
        "natural_frequencies_rad_s": {
            "u2": natural_frequencies_rad_s(params, args.modes, 2).tolist(),
            "u3": natural_frequencies_rad_s(params, args.modes, 3).tolist(),
        },
        "modal_integrals": _modal_integrals(params, basis),
    }
    json.dump(report, sys.stdout, indent=2)
    print()
    return 0


def _register_modes(subparsers: argparse._SubParsersAction) -> None:
    modes = subparsers.add_parser(
        "modes", help="Eq. (10) roots, frequencies and modal integrals (JSON)",
        description="Exact tip-mass modes: beta roots, natural frequencies [rad/s] "
                    "and modal integrals (SI), as JSON.")
    add_beam_preset(modes)
    modes.add_argument("--modes", type=mode_count, default=3, help="number of modes (default 3)")
    modes.set_defaults(handler=cmd_modes)


# --------------------------------------------------------------------------- #
# simulate
# --------------------------------------------------------------------------- #
def drive_frequency(text: str) -> str | float:
    """'resonance' or a finite frequency >= 1 rad/s (an argparse type)."""
    if text == "resonance":
        return text
    value = finite_float(text)
    if value < 1.0:
        raise argparse.ArgumentTypeError(f"drive frequency must be >= 1 rad/s or 'resonance', got {text!r}")
    return value


def _motion_from_args(args: argparse.Namespace) -> BaseMotion:
    from gyro_sim_ros.physics.motion import BaseMotion

    def triple(prefix: str, suffix: str = "") -> tuple[float, float, float]:
        return tuple(getattr(args, f"{prefix}{i}{suffix}") for i in (1, 2, 3))
    return BaseMotion(velocity=triple("v"), acceleration=triple("v", "_dot"),
                      angular_velocity=triple("omega"), angular_acceleration=triple("omega", "_dot"))


def _drive_rad_s(args: argparse.Namespace, params) -> float:
    if args.drive_frequency == "resonance":
        from gyro_sim_ros.physics.modes import natural_frequencies_rad_s
        return float(natural_frequencies_rad_s(params, 1, direction=3)[0])
    return float(args.drive_frequency)


def _tip_track(args, model, time_s, drive: HarmonicDrive, drive_rad_s: float,
               motion: BaseMotion) -> np.ndarray:
    """(N, 2) tip deflections u2, u3 [m] at ``time_s`` with the chosen solver."""
    from gyro_sim_ros.physics.inputs import DriveInput, ramp_inputs
    from gyro_sim_ros.physics.reference import drive_forces, ramp_motion, simulate_reference, tip_displacements
    from gyro_sim_ros.physics.track import simulate_track
    if args.solver == "reference":
        result = simulate_reference(model, time_s, ramp_motion(motion), drive_forces(drive))
        return np.column_stack([result.tip_u2_m, result.tip_u3_m])
    phase = 0.0
    engine_drive = DriveInput(tuple(drive.amplitude_n * drive.unit_vector), drive_rad_s, phase)
    _, states = simulate_track(model, time_s, ramp_inputs(motion, time_s), engine_drive)
    return np.column_stack(tip_displacements(model, states))


def cmd_simulate(args: argparse.Namespace) -> int:
    """CSV t,u2_tip,u3_tip [s, m] of a driven simulation from rest."""
    from gyro_sim_ros.physics.damping import ModalDamping
    from gyro_sim_ros.physics.equations import BeamModel
    from gyro_sim_ros.physics.forces import HarmonicDrive
    params = preset(args.preset)
    damping = ModalDamping() if args.q is None else ModalDamping.uniform(args.q)
    model = BeamModel.build(params, args.modes, damping=damping)
    if args.periods * args.samples_per_period > MAX_SAMPLES:
        raise GyroSimError(f"--periods x --samples-per-period must be <= {MAX_SAMPLES}")
    drive_rad_s = _drive_rad_s(args, params)
    drive = HarmonicDrive(args.drive_force, drive_rad_s, direction=3)
    period = 2.0 * np.pi / drive_rad_s
    time_s = np.arange(args.periods * args.samples_per_period + 1) * (period / args.samples_per_period)
    tips = _tip_track(args, model, time_s, drive, drive_rad_s, _motion_from_args(args))
    print("t,u2_tip,u3_tip")
    for t, (u2, u3) in zip(time_s, tips, strict=True):
        print(f"{t:.12g},{u2:.12g},{u3:.12g}")
    return 0


def _add_base_motion(sim: argparse.ArgumentParser) -> None:
    for name, unit in (("omega", "rad/s"), ("v", "m/s")):
        for i in (1, 2, 3):
            sim.add_argument(f"--{name}{i}", type=finite_float, default=0.0, help=f"{name}{i} [{unit}]")
            sim.add_argument(f"--{name}{i}-dot", type=finite_float, default=0.0,
                             help=f"d{name}{i}/dt [{unit}/s], constant")


def _register_simulate(subparsers: argparse._SubParsersAction) -> None:
    sim = subparsers.add_parser(
        "simulate", help="driven beam under base motion (CSV t,u2_tip,u3_tip)",
        description="Simulate the beam from rest, driven by F sin(w_d t) along a3 at the "
                    "tip, under constant base motion (a given rate makes its quantity grow "
                    "linearly). CSV t,u2_tip,u3_tip [s, m].")
    add_beam_preset(sim)
    sim.add_argument("--modes", type=mode_count, default=2, help="modes per bending direction (default 2)")
    sim.add_argument("--drive-force", type=finite_float, default=10e-9, help="drive amplitude F [N]")
    sim.add_argument("--drive-frequency", type=drive_frequency, default="resonance",
                     help="'resonance' (first Eq. 10 frequency of u3) or a value [rad/s]")
    sim.add_argument("--periods", type=positive_int, default=20, help="drive periods to simulate")
    sim.add_argument("--samples-per-period", type=positive_int, default=64, help="output samples per period")
    sim.add_argument("--q", type=finite_float, default=None, help="quality factor of every mode (default: undamped)")
    _add_base_motion(sim)
    sim.add_argument("--solver", choices=["engine", "reference"], default="engine",
                     help="engine: exact stepping, motion held at each sample interval's midpoint "
                          "(default); reference: scipy solve_ivp DOP853 on the continuous ramp")
    sim.set_defaults(handler=cmd_simulate)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``frequency``, ``modes`` and ``simulate`` (the cli package contract)."""
    _register_frequency(subparsers)
    _register_modes(subparsers)
    _register_simulate(subparsers)


__all__ = ["register", "cmd_frequency", "cmd_modes", "cmd_simulate", "drive_frequency",
           "MAX_SAMPLES", "MAX_MODES", "mode_count"]
