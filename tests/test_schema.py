"""The declared scenario schema: JSON Schema export, values that round-trip, YAML 1.2 loading limits."""

from __future__ import annotations

import json
import time
from pathlib import Path

import jsonschema
import pytest
import yaml

from impctl.cli import main
from impctl.exceptions import ScenarioError
from impctl.loading import load_document, load_scenario, parse_yaml, read_yaml
from impctl.resources import bundled_scenarios, data_dir
from impctl.schema import IdentificationScenario, Scenario, json_schema

QUICKSTART = data_dir("scenarios") / "quickstart.yaml"
BUNDLED = sorted(bundled_scenarios())


@pytest.fixture(scope="module")
def validator():
    schema = json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_scenario_matches_the_exported_schema_and_round_trips(name, validator):
    path = bundled_scenarios()[name]
    raw = read_yaml(path)
    errors = sorted(validator.iter_errors(raw), key=str)
    assert not errors, [e.message for e in errors[:3]]
    doc = load_document(path)
    # the resolved value (every default written out) is valid against the schema too
    assert not list(validator.iter_errors(doc.to_dict()))
    cls = type(doc)
    assert cls.model_validate_json(doc.model_dump_json()) == doc
    text = yaml.safe_dump(doc.to_dict(), sort_keys=False)
    again = cls.from_dict(parse_yaml(text))
    assert again == doc and hash(again) == hash(doc)
    assert json.dumps(again.to_dict()) == json.dumps(doc.to_dict())  # bit-identical numbers


def test_schema_command_prints_the_json_schema(capsys, tmp_path):
    assert main(["schema"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json_schema()
    out = tmp_path / "s.json"
    assert main(["schema", "--out", str(out)]) == 0
    assert json.loads(out.read_text()) == printed


def test_schema_rejects_what_the_loader_rejects(validator, tmp_path):
    raw = read_yaml(QUICKSTART)
    raw["controller"]["params"]["damping_limits"] = [0, 1]  # robosuite's mistake
    assert any("damping_limits" in e.message for e in validator.iter_errors(raw))
    raw = read_yaml(QUICKSTART)
    raw["environment"]["stifness_npm"] = 1.0
    assert list(validator.iter_errors(raw))
    raw = read_yaml(QUICKSTART)
    raw["reference"]["kind"] = "spline"
    assert list(validator.iter_errors(raw))


def test_a_scenario_is_an_immutable_value():
    s = load_scenario(QUICKSTART)
    with pytest.raises(Exception, match="frozen"):
        s.seed = 3  # type: ignore[misc]
    with pytest.raises(TypeError):
        s.controller.params["stiffness"] = 1.0  # type: ignore[index]
    assert isinstance(s.controller.params["stiffness"], tuple)
    assert s.source == str(QUICKSTART)
    # provenance is not content: the same scenario built in code compares equal
    assert Scenario.from_dict(s.to_dict()) == s and Scenario.from_dict(s.to_dict()).source is None


def _write(tmp_path: Path, text: str | bytes, name="s.yaml") -> str:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


def test_yaml_1_2_numbers_and_booleans():
    doc = parse_yaml("a: 1e5\nb: 1.0e+5\nc: 010\nd: 0x1F\ne: 0o17\nf: yes\ng: on\nh: true\ni: .5\nj: 2026-01-02\nk: ~\n")
    assert doc == {"a": 1e5, "b": 1e5, "c": 10, "d": 31, "e": 15, "f": "yes", "g": "on", "h": True, "i": 0.5,
                   "j": "2026-01-02", "k": None}
    assert isinstance(doc["a"], float)
    s = load_scenario(QUICKSTART, ["environment.stiffness_npm=5e3"])
    assert s.environment.stiffness_npm == 5000.0


def test_duplicate_key_names_the_key_and_both_lines(tmp_path):
    f = _write(tmp_path, "name: a\nseed: 1\nrobot:\n  name: ur10\n  name: panda\n")
    with pytest.raises(ScenarioError) as info:
        read_yaml(Path(f))
    assert str(info.value) == f"{f}: duplicate key 'name' (line 5; first given on line 4)"


def test_scalar_where_a_mapping_is_expected(tmp_path, capsys):
    raw = read_yaml(QUICKSTART)
    raw["plant"] = 5
    f = _write(tmp_path, yaml.safe_dump(raw))
    code = main(["validate", f])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err == (
        f"impctl: error: {f}: plant: expected a mapping with keys [actuation_delay_steps, actuator_bandwidth_hz, "
        "friction, joint_damping, motor, payload, perturbation, sensing_delay_steps, sensors, torque_limits, "
        "transmission], got int 5"
    )
    raw = read_yaml(QUICKSTART)
    raw["controller"]["params"] = "stiff"
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError, match=r"controller\.params: expected a mapping, got str 'stiff'"):
        load_scenario(f)


def test_not_utf8_and_non_string_top_level_key(tmp_path):
    f = _write(tmp_path, b"name: caf\xe9\n")
    with pytest.raises(ScenarioError) as info:
        read_yaml(Path(f))
    assert str(info.value) == f"{f}: not UTF-8 text: byte 0xe9 at offset 9 (line 1); save the file as UTF-8"
    f = _write(tmp_path, "name: x\n3: y\n")
    with pytest.raises(ScenarioError) as info:
        read_yaml(Path(f))
    assert str(info.value) == f"{f}: top-level keys must be strings, got '3' (line 2)"


def test_file_size_limit(tmp_path):
    from impctl import loading

    f = _write(tmp_path, "name: x\n" + "# padding\n" * (loading.MAX_FILE_BYTES // 10 + 1))
    with pytest.raises(ScenarioError, match=rf"larger than {loading.MAX_FILE_BYTES} bytes \(limit impctl\.loading"):
        read_yaml(Path(f))


def test_alias_bomb_is_refused_quickly_with_a_short_message(tmp_path):
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    f = _write(tmp_path, "\n".join(lines) + "\n")  # 9**10 ≈ 3.5e9 strings when expanded
    t0 = time.perf_counter()
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    elapsed = time.perf_counter() - t0
    msg = str(info.value)
    assert "has more than 100000 nodes with its aliases expanded (limit impctl.loading.MAX_EXPANDED_NODES" in msg
    assert len(msg) < 300
    assert elapsed < 5.0, elapsed  # generous: the refusal walks each node once (~ms)
    f = _write(tmp_path, "a: &x [1, *x]\n")
    with pytest.raises(ScenarioError, match="recursive alias"):
        read_yaml(Path(f))


def test_error_messages_are_bounded(tmp_path):
    raw = read_yaml(QUICKSTART)
    raw["name"] = list(range(2000))
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert str(info.value) == f"{f}: name: expected a string, got a list of 2000 items"
    raw = read_yaml(QUICKSTART)
    raw["simulation"]["integrator"] = "x" * 50_000
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert len(str(info.value)) < 1000 + len(f)


def test_identification_scenarios_use_the_same_schema(tmp_path):
    raw = read_yaml(bundled_scenarios()["ur10_identification"])
    doc = load_document(bundled_scenarios()["ur10_identification"])
    assert isinstance(doc, IdentificationScenario) and doc.identification.model.method == "physically_consistent"
    # the robot and plant sections are the run scenarios' own: the same messages
    raw["plant"]["sensors"] = {"force_noise": "pink"}
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_document(f)
    assert str(info.value) == f"{f}: plant.sensors.force_noise: got 'pink'; accepted: gaussian, uniform"
    raw = read_yaml(bundled_scenarios()["ur10_identification"])
    raw["identification"]["model"]["compare"] = ["ols", "magic"]
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_document(f)
    assert str(info.value) == (
        f"{f}: identification.model.compare: expected a list of methods from ols, wls, physically_consistent, "
        "roveda_mass_com, got a list of 2 items ['ols', 'magic']"
    )
    raw = read_yaml(bundled_scenarios()["ur10_identification"])
    del raw["identification"]["validation"]["reference"]
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_document(f)
    assert str(info.value) == f"{f}: identification.validation: needs a 'reference' (or a 'log')"


def test_key_paths_inside_lists_and_kinds(tmp_path):
    raw = read_yaml(bundled_scenarios()["duan_doll_box"])
    raw["environment"]["pulses"][2]["t_off_s"] = 1.0
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert str(info.value) == f"{f}: environment.pulses[2].t_off_s: must be after t_on_s (12.0 s), got 1.0"
    raw = read_yaml(QUICKSTART)
    raw["environment"]["kind"] = "wall"
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert str(info.value) == f"{f}: environment.kind: got 'wall'; accepted: free, plane, moving_plane, force_pulses, varying_plane"
    raw = read_yaml(QUICKSTART)
    raw["reference"]["durtion"] = 1.0
    f = _write(tmp_path, yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f)
    assert str(info.value).startswith(f"{f}: reference.durtion: unknown key of a 'quintic' reference; accepted: kind, ")


def test_validate_does_not_build_the_expensive_parts(monkeypatch, capsys):
    """Duan's controller learns in its constructor; ``impctl validate`` checks its parameters only."""
    import impctl.controllers.duan_unified as duan

    def refuse(*args, **kwargs):
        raise AssertionError("validate learned a motion model")

    monkeypatch.setattr(duan, "learn_motion_model", refuse)
    monkeypatch.setattr(duan, "learn_impedance_profile", refuse)
    path = str(bundled_scenarios()["duan_doll_box"])
    assert main(["validate", path]) == 0, capsys.readouterr().err
    assert main(["validate", path, "--set", "controller.params.on_unstable=ignore"]) == 2
    assert capsys.readouterr().err.strip().endswith(
        "controller.params.on_unstable: expected one of ['refuse', 'clamp', 'accept'], got 'ignore'"
    )
