"""Reproduction of the paper: its figures (printed vs corrected), claims, error budget, sensitivities.

``gyro-sim paper --out DIR`` runs everything (:func:`gyro_sim_ros.paper.report.write_paper`);
``gyro-sim budget`` the error budget alone. docs/PAPER_REPRODUCTION.md is the guide.
"""

__all__ = ["BUDGET_PRESETS", "VARIANT_LABELS"]

#: The sensor presets of the error budget (``paper.budget.sensor_preset``; here, light, for the CLI).
BUDGET_PRESETS = ("table3", "table3_matched", "table3_ideal", "paper_open_loop")

#: The three model variants of a response figure and how they are labelled.
VARIANT_LABELS = {
    "printed": "paper as printed (Eqs. 15-17)",
    "corrected": "corrected, undamped",
    "corrected_q": "corrected, Q = 1000",
}
