"""Tolerance files: the default set re-derived from its process figures, and every validation error."""

import dataclasses
import math
import re

import numpy as np
import pytest
import yaml

from gyro_sim_ros.errors import InputError
from gyro_sim_ros.physics.parameters import TABLE3
from gyro_sim_ros.population.tolerances import (
    MAX_RELATIVE,
    absolute_bound,
    load_tolerances,
    parse_tolerances,
    tolerance_dir,
)
from gyro_sim_ros.sensor.config import SensorConfig

DEFAULT = "surface_micromachined"
BEAM = "device.beam."


def test_default_set_loads_with_its_parameters():
    tolerances = load_tolerances(DEFAULT)
    assert tolerances.name == DEFAULT
    assert BEAM + "i22_m4" in tolerances.paths and BEAM + "i33_m4" in tolerances.paths
    assert tolerances.misalignment is not None and not tolerances.misalignment.relative
    np.testing.assert_allclose(tolerances.correlation, tolerances.correlation.T)


def test_default_set_cross_section_is_the_square_table3_beam():
    # I22 = I33 = w^4/12 and m = rho w t with polysilicon's 2330 kg/m^3: the file's
    # 2.8 um square cross-section (its derivation's premise) is the Table 3 beam.
    width_m = (12 * TABLE3.i22_m4) ** 0.25
    assert width_m == pytest.approx(2.8e-6, rel=1e-3)
    assert TABLE3.mass_per_length_kg_m / width_m**2 == pytest.approx(2330, rel=0.02)


def test_default_set_widths_and_correlations_follow_from_the_process_sigmas():
    # Independent (rho, t, w, A) relative sigmas as the file's sources state them;
    # m = rho w t, I22 = w t^3/12, I33 = t w^3/12, M_L = rho t A add in logs.
    sigma = {"rho": 0.01, "t": 0.15 / 2.0 / 2.0, "w": 0.1e-6 / 2.8e-6, "A": 0.01}
    exponents = {"mass_per_length_kg_m": {"rho": 1, "t": 1, "w": 1},
                 "i22_m4": {"t": 3, "w": 1}, "i33_m4": {"t": 1, "w": 3},
                 "tip_mass_kg": {"rho": 1, "t": 1, "A": 1}}

    def covariance(a, b):
        return sum(exponents[a].get(s, 0) * exponents[b].get(s, 0) * v**2 for s, v in sigma.items())

    tolerances = load_tolerances(DEFAULT)
    by_path = {t.path: t for t in tolerances.scalars}
    for name in exponents:
        assert by_path[BEAM + name].relative
        assert by_path[BEAM + name].width == pytest.approx(math.sqrt(covariance(name, name)), rel=2e-3)
    for a in exponents:
        for b in exponents:
            rho = covariance(a, b) / math.sqrt(covariance(a, a) * covariance(b, b))
            i, j = tolerances.paths.index(BEAM + a), tolerances.paths.index(BEAM + b)
            assert tolerances.correlation[i, j] == pytest.approx(rho, abs=2e-4)


def test_default_file_states_its_sources():
    data = yaml.safe_load((tolerance_dir() / f"{DEFAULT}.yaml").read_text())
    assert {"thickness", "width", "youngs_modulus", "misalignment"} <= set(data["sources"])


def _document(**parameters):
    return {"parameters": parameters or {BEAM + "length_m": {"distribution": "normal", "relative": 0.01}}}


@pytest.mark.parametrize("data, message", [
    ([1, 2], "must be a mapping"),
    ({"parameters": {}}, "non-empty mapping"),
    ({"parameters": {"x": 1}, "extra": 1}, "unknown keys"),
    (_document(**{"sensor.length_m": {"distribution": "normal", "relative": 0.1}}), "must start with"),
    (_document(**{BEAM + "width_m": {"distribution": "normal", "relative": 0.1}}), "no field 'width_m'"),
    (_document(**{BEAM + "length_m": 0.1}), "expected a mapping"),
    (_document(**{BEAM + "length_m": {"distribution": "lognormal", "relative": 0.1}}), "distribution"),
    (_document(**{BEAM + "length_m": {"distribution": "normal"}}), "exactly one"),
    (_document(**{BEAM + "length_m": {"distribution": "normal", "relative": 0.1, "absolute": 1}}),
     "exactly one"),
    (_document(**{BEAM + "length_m": {"distribution": "normal", "relative": -0.1}}), ">= 0"),
    (_document(**{BEAM + "length_m": {"distribution": "normal", "relative": 0.5}}), "relative width"),
    (_document(**{BEAM + "length_m": {"distribution": "normal", "relative": 0.1, "sigma": 1}}),
     "unknown keys"),
    (_document(**{"device.drive_spring_n_per_m": {"distribution": "normal", "relative": 0.1}}),
     "nominal value is 0"),
    (_document(**{"mounting.misalignment_rad": {"distribution": "normal", "relative": 0.1}}), "absolute"),
    (_document(**{"electronics.samples_per_period": {"distribution": "normal", "absolute": 1}}),
     "integer field"),
    (_document(**{"device.n_modes": {"distribution": "normal", "absolute": 1}}), "integer field"),
    (_document(**{"noise.thermomechanical": {"distribution": "normal", "absolute": 1}}), "not a number"),
    (_document(**{BEAM + "i33_m4": {"distribution": "normal", "relative": 0.1},
                  "device.frequency_split_hz": {"distribution": "normal", "absolute": 10}}), "give one"),
])
def test_invalid_tolerances_are_refused_with_the_reason(data, message):
    with pytest.raises(InputError, match=message):
        parse_tolerances(data)


def _two(correlations):
    return {"parameters": {BEAM + "length_m": {"distribution": "normal", "relative": 0.01},
                           BEAM + "i22_m4": {"distribution": "normal", "relative": 0.01},
                           BEAM + "tip_mass_kg": {"distribution": "uniform", "relative": 0.01}},
            "correlations": correlations}


@pytest.mark.parametrize("correlations, message", [
    ("0.5", "must be a list"),
    ([[BEAM + "length_m", BEAM + "i22_m4"]], "expected"),
    ([[BEAM + "length_m", BEAM + "E", 0.5]], "not a scalar parameter"),
    ([[BEAM + "length_m", BEAM + "length_m", 0.5]], "with itself"),
    ([[BEAM + "length_m", BEAM + "i22_m4", 1.0]], r"\(-1, 1\)"),
    ([[BEAM + "length_m", BEAM + "i22_m4", 0.5], [BEAM + "i22_m4", BEAM + "length_m", 0.4]], "twice"),
    # a strongly tied to b and c, but b and c strongly opposed: no such correlation matrix.
    ([[BEAM + "length_m", BEAM + "i22_m4", 0.9], [BEAM + "length_m", BEAM + "tip_mass_kg", 0.9],
      [BEAM + "i22_m4", BEAM + "tip_mass_kg", -0.9]], "not positive definite"),
])
def test_invalid_correlations_are_refused(correlations, message):
    with pytest.raises(InputError, match=message):
        parse_tolerances(_two(correlations))


def test_file_errors_name_the_file(tmp_path):
    with pytest.raises(InputError, match="unknown tolerance set 'nope'.*surface_micromachined"):
        load_tolerances("nope")
    with pytest.raises(InputError, match="cannot read"):
        load_tolerances(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("parameters: [unclosed\n")
    with pytest.raises(InputError, match="not valid YAML"):
        load_tolerances(bad)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("parameters: {device.beam.length_m: {distribution: normal}}\n")
    with pytest.raises(InputError, match=f"{wrong}.*exactly one"):
        load_tolerances(wrong)


@pytest.mark.parametrize("path, width, message", [
    ("mounting.misalignment_rad", 10.0, r"absolute width 10 > 0\.05 \(a misalignment is a small rotation"),
    (BEAM + "length_m", 1e-3, r"absolute width 0\.001 > 8e-05 \(0\.2 x the nominal 0\.0004"),
    ("noise.rate_random_walk_deg_h_sqrt_h", 0.5, "nominal value is 0 and the field cannot be negative"),
    ("device.frequency_split_hz", 5000.0, r"> 2089 \(0\.2 x the drive frequency 1\.044e\+04 Hz"),
    ("device.drive_spring_n_per_m", 0.05, "tip stiffness"),
])
def test_absurd_absolute_widths_are_refused_naming_file_key_and_reason(tmp_path, path, width, message):
    wide = tmp_path / "wide.yaml"
    wide.write_text(f"parameters: {{{path}: {{distribution: normal, absolute: {width}}}}}\n")
    with pytest.raises(InputError, match=f"{re.escape(str(wide))}: tolerance parameter '{path}': .*{message}"):
        load_tolerances(wide)


def test_a_relative_width_that_makes_negative_lengths_is_refused_naming_the_file(tmp_path):
    wide = tmp_path / "wide.yaml"
    wide.write_text(f"parameters: {{{BEAM}length_m: {{distribution: normal, relative: 5}}}}\n")
    with pytest.raises(InputError, match=re.escape(f"{wide}: tolerance parameter '{BEAM}length_m': relative "
                                                   "width 5 > 0.2")):
        load_tolerances(wide)


def test_widths_within_the_physical_bounds_are_accepted():
    within = parse_tolerances(_document(**{
        "mounting.misalignment_rad": {"distribution": "normal", "absolute": 0.05},
        BEAM + "length_m": {"distribution": "uniform", "absolute": 0.2 * 400e-6},
        "noise.rate_random_walk_deg_h_sqrt_h": {"distribution": "normal", "absolute": 0.0},
        "device.frequency_split_hz": {"distribution": "normal", "absolute": 100.0},
        "device.sense_spring_n_per_m": {"distribution": "normal", "absolute": 1e-3}}))
    assert within.misalignment.width == 0.05 and len(within.scalars) == 4


def test_the_spring_bound_is_a_fifth_of_the_stiffness_that_cancels_the_drive_mode():
    nominal = SensorConfig()
    bound, _ = absolute_bound("device.drive_spring_n_per_m", nominal)
    omega_drive = nominal.device.natural_frequencies_rad_s()[0]
    cancelling = dataclasses.replace(nominal.device, drive_spring_n_per_m=bound / MAX_RELATIVE)
    assert cancelling.natural_frequencies_rad_s()[0] < 1e-3 * omega_drive
    # at the bound itself the drive frequency drops by 1 - sqrt(1 - 0.2), ~10.6 %
    at_bound = dataclasses.replace(nominal.device, drive_spring_n_per_m=bound)
    assert at_bound.natural_frequencies_rad_s()[0] == pytest.approx(omega_drive * math.sqrt(1 - MAX_RELATIVE))
