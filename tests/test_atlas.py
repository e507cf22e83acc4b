"""The robustness atlas: every entry of methods.yaml is well formed; a tiny atlas runs end to end."""

from __future__ import annotations

import numpy as np

from impctl.atlas import atlas_figure, methods, run_atlas, texts_outside
from impctl.scenario import load_scenario
from impctl.sweep import SerialEngine


def test_every_atlas_entry_names_valid_keys_and_scenarios():
    for name, entry in methods().items():
        assert {"title", "scenario", "headline", "baseline", "maps"} <= set(entry), name
        for mp in entry["maps"]:
            for axis in (mp["x"], mp["y"]):  # a list-valued key names its ticks, one per value
                if any(isinstance(v, list) for v in axis["values"]):
                    assert len(axis.get("ticks", [])) == len(axis["values"]), (name, axis["key"])
            for side in (entry, entry["baseline"]):
                # the extreme corner of each map validates (keys exist, values accepted)
                sets = [*side.get("set", []), f"{mp['x']['key']}={mp['x']['values'][-1]}",
                        f"{mp['y']['key']}={mp['y']['values'][-1]}"]
                if "duan" in side["scenario"]:
                    continue  # its constructor learns the motion model (seconds): checked by the atlas run
                load_scenario(side["scenario"], sets)


def test_a_tiny_atlas_writes_heat_maps_and_one_page(tmp_path):
    entry = {
        "title": "quickstart against a softer controller",
        "scenario": "quickstart",
        "set": ["simulation.duration_s=0.3"],
        "headline": {"metric": "metrics.position_error_rms_m", "label": "position error RMS (m)"},
        "baseline": {"label": "bound it cannot meet", "scenario": "quickstart",
                     "set": ["simulation.duration_s=0.3", "task.failure.position_error_max_m=1.0e-9"]},
        "maps": [{"x": {"key": "environment.stiffness_npm", "values": [2000, 8000], "label": "k (N/m)"},
                  "y": {"key": "controller.params.damping_ratio", "values": [0.7, 1.0], "label": "ζ"}}],
    }
    out = run_atlas("tiny", tmp_path, SerialEngine(), entry=entry)
    cells = out["map1_stiffness_npm_x_damping_ratio"]
    assert np.array_equal(cells["method"]["success"], [[1.0, 1.0], [1.0, 1.0]])
    assert np.array_equal(cells["baseline"]["success"], [[0.0, 0.0], [0.0, 0.0]])
    assert np.all(np.isfinite(cells["method"]["headline"]))
    assert (tmp_path / "map1_stiffness_npm_x_damping_ratio.png").stat().st_size > 10_000
    page = (tmp_path / "index.html").read_text()
    assert page.count("data:image/png;base64,") == 1 and "baseline: bound it cannot meet" in page


def test_atlas_figure_keeps_every_label_inside_the_figure():
    # long labels like the real entries' (and longer): the figure wraps them to fit
    mp = {"x": {"values": [1000, 5000, 20000], "label": "plate stiffness of the compliant environment (N/m) " * 2},
          "y": {"values": [0, 1, 2, 4], "label": "actuation delay (control periods of 8 ms each, every joint)"}}
    s = np.array([[1, 0.5, 0], [1, 1, 1], [0, 0, 0], [1, 1, np.nan]])
    panels = [("method: " + "a long descriptive method label " * 3, s, 3 * s + 0.01),
              ("baseline: constant stiffness K = 800 N/m (K_max; no variable impedance), longer", s, 100 * s + 0.01)]
    fig = atlas_figure("Duan et al. — sequential LfD with variable impedance (4-DoF WAM, tennis-ball placement), "
                       "a title longer than the figure is wide", mp, panels,
                       "tool position error RMS vs the learned path over the last quarter of the trial (m)")
    assert texts_outside(fig) == []
    # the check itself sees a clipped label
    fig.axes[0].set_xlabel("x" * 400)
    assert "x" * 400 in texts_outside(fig)


def test_a_list_valued_axis_matches_its_table_cells():
    from impctl.atlas import _same

    # the sweep table holds a list-valued key as JSON text
    assert _same("[0.05, 0.05, 0.0]", [0.05, 0.05, 0])
    assert not _same("[0.05, 0.05, 0.0]", [0.1, 0.1, 0])
    assert not _same("[0.05, 0.05]", [0.05, 0.05, 0])
    assert _same(2, 2.0) and not _same(2, 3)
