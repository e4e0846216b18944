"""``gyro-sim demo``: a short tour of the physics core."""

from __future__ import annotations

import argparse


def cmd_demo(args: argparse.Namespace) -> int:
    """Table 3 frequencies and a driven beam under omega1 (sense deflection grows with it)."""
    import numpy as np

    from gyro_sim_ros.physics.damping import ModalDamping
    from gyro_sim_ros.physics.engine import BeamEngine
    from gyro_sim_ros.physics.equations import BeamModel
    from gyro_sim_ros.physics.inputs import DriveInput
    from gyro_sim_ros.physics.modes import natural_frequencies_rad_s
    from gyro_sim_ros.physics.motion import BaseMotion
    from gyro_sim_ros.physics.parameters import preset
    params = preset("table3")
    freqs = natural_frequencies_rad_s(params, 3)
    print(f"Table 3 microgyroscope, r = M_L/(mL) = {params.mass_ratio:.4f}")
    print("natural frequencies (Eq. 10) [rad/s]: " + ", ".join(f"{f:.1f}" for f in freqs))
    model = BeamModel.build(params, 2, damping=ModalDamping.uniform(1000.0))
    period = 2 * np.pi / freqs[0]
    for omega1 in (0.0, 20.0, 60.0):
        engine = BeamEngine(model, DriveInput((0.0, 1e-9), float(freqs[0])))
        engine.step(40 * period, BaseMotion(angular_velocity=(omega1, 0, 0)))
        tips = engine.step(5 * period, BaseMotion(angular_velocity=(omega1, 0, 0)),
                           sample_offsets_s=np.linspace(0, 5 * period, 161))
        print(f"omega1 = {omega1:5.1f} rad/s: drive |u3| = {np.abs(tips[:, 1]).max():.3e} m,"
              f" sense |u2| = {np.abs(tips[:, 0]).max():.3e} m after 45 periods (Q = 1000, F = 1 nN)")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``demo`` (the cli package contract)."""
    demo = subparsers.add_parser("demo", help="a short tour of the physics core",
                                 description="Print the Table 3 frequencies and a short driven "
                                             "simulation.")
    demo.set_defaults(handler=cmd_demo)


__all__ = ["register", "cmd_demo"]
