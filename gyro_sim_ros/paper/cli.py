"""The paper commands of ``gyro-sim``: ``paper`` (everything), ``budget`` (error budget), ``figures`` (quick subset).

``register(subparsers)`` adds them; each handler returns an exit code and raises
:class:`~gyro_sim_ros.errors.InputError` on bad input.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from gyro_sim_ros.cli.arguments import output_folder


def cmd_paper(args: argparse.Namespace) -> int:
    """Write the whole reproduction into --out and print the claims summary."""
    from gyro_sim_ros.paper.report import write_paper
    result = write_paper(Path(args.out))
    counts: dict[str, int] = {}
    for claim in result["claims"]:
        counts[claim.verdict] = counts.get(claim.verdict, 0) + 1
        print(f"{claim.key:<22} {claim.verdict:<14} {claim.number}")
    print("claims: " + ", ".join(f"{n} {verdict}" for verdict, n in counts.items()))
    print(f"{len(result['paths'])} files in {args.out} ({result['seconds']:.1f} s)")
    return 0


def cmd_budget(args: argparse.Namespace) -> int:
    """Print the error budget table; write CSV, markdown and the bar chart into --out."""
    from gyro_sim_ros.paper.budget import error_budget, write_budget
    from gyro_sim_ros.paper.envelopes import load_envelope
    envelope = load_envelope(args.envelope)
    written = write_budget(error_budget(args.preset, envelope, seed=args.seed), args.preset, envelope, Path(args.out))
    print(written["text"])
    print(written["png"])
    return 0


def cmd_figures(args: argparse.Namespace) -> int:
    """Write the Fig. 3/4 CSV and PNGs (and the corrected response cases)."""
    from gyro_sim_ros.paper.legacy_figures import figures_3_4, response_figures
    from gyro_sim_ros.physics.parameters import preset
    paths = figures_3_4(preset(args.preset), Path(args.out), args.omega1_max)
    if not args.no_responses:
        paths += response_figures(preset("table3"), Path(args.out))
    for path in paths:
        print(path)
    return 0


def _omega1_max(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be finite and > 0: {text!r}")
    return value


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value < 2**31:
        raise argparse.ArgumentTypeError(f"must be in [0, 2**31): {text!r}")
    return value


def register(subparsers) -> None:
    """Add ``paper``, ``budget`` and ``figures`` to a ``gyro-sim`` subparsers object."""
    from gyro_sim_ros.paper import BUDGET_PRESETS as PRESETS
    from gyro_sim_ros.physics.parameters import PRESETS as BEAM_PRESETS
    paper = subparsers.add_parser("paper", help="reproduce the paper: Figs. 3-13 (printed vs corrected), key "
                                  "numbers, claims, error budget, sensitivities",
                                  description="Write every reproduction artefact into --out "
                                              "(docs/PAPER_REPRODUCTION.md describes them).")
    paper.add_argument("--out", type=output_folder, default="out/paper",
                       help="output folder (default out/paper)")
    paper.set_defaults(handler=cmd_paper)

    budget = subparsers.add_parser("budget", help="rate error per input source (engine + sensor chain), deg/s",
                                   description="Error budget of the emulated gyro: each input source applied "
                                               "alone at its envelope magnitude; table, CSV and bar chart.")
    budget.add_argument("--preset", choices=PRESETS, default="table3", help="sensor preset (default table3)")
    budget.add_argument("--envelope", default="automotive",
                        help="automotive, aerospace or a JSON/YAML file with the envelope keys")
    budget.add_argument("--out", type=output_folder, default="out/budget",
                        help="output folder (default out/budget)")
    budget.add_argument("--seed", type=_seed, default=0, help="noise seed (default 0)")
    budget.set_defaults(handler=cmd_budget)

    fig = subparsers.add_parser("figures", help="write the paper's Figs. 3-4 (CSV + PNG)",
                                description="Recompute Figs. 3 and 4 (beam vs rotor frequencies, --preset) and "
                                            "the Table 3 response cases of Figs. 6-13 (engine, undamped) as CSV "
                                            "and PNG. `gyro-sim paper` is the full reproduction.")
    fig.add_argument("--preset", choices=sorted(BEAM_PRESETS), default="table1",
                     help="beam parameters (default table1)")
    fig.add_argument("--out", type=output_folder, default="out/figures",
                     help="output folder (default out/figures)")
    fig.add_argument("--omega1-max", type=_omega1_max, default=100.0, help="largest omega1 [rad/s]")
    fig.add_argument("--no-responses", action="store_true",
                     help="only Figs. 3-4 (skip the Table 3 response cases of Figs. 6-13)")
    fig.set_defaults(handler=cmd_figures)

