"""The one table of metric units (impctl/units.py), as the plots, summary.json, console and viewer use it."""

from __future__ import annotations

import pytest

from impctl.units import metric_unit, units_of, with_unit


@pytest.mark.parametrize("name,unit", [
    ("f_max", "N"), ("f_s", "N"),                      # Roveda: forces, not (–) and (s)
    ("Gp", "–"), ("xi", "–"), ("n_peaks", "count"),
    ("force_rms_error_n", "N"), ("position_error_rms_m", "m"), ("torque_total_variation_nm", "N·m"),
    ("force_settling_time_s", "s"), ("z_bar_max_radps", "rad/s"), ("G_d_nspm", "N·s/m"),
    ("stiffness_npm", "N/m"), ("joint_error_max_rad", "rad"), ("lambda_max_n2", "N²"),
    ("saturation_fraction", "–"),
])
def test_units_of_metric_names(name, unit):
    assert metric_unit(name) == unit


def test_unknown_names_have_no_guessed_unit():
    assert metric_unit("mystery") is None
    assert with_unit("mystery", 2.5) == "2.5"
    assert with_unit("force_max_n", 10.52891) == "10.5289 N"
    assert with_unit("Gp", 1.5) == "1.5"


def test_units_of_records_for_summary_json():
    units = units_of({"force_max_n": 1.0, "stop_reason": "x", "learned": {"f_s": 2.0, "diverged": True}},
                     {"k": 1, "f_max": 3.0, "R": [0.1, 0.2], "mystery": 4.0})
    assert units == {"R": "N·m", "f_max": "N", "f_s": "N", "force_max_n": "N", "k": "count"}
