"""uvms_model/scenario.py: the article's initial pose, scenario variants, validation messages."""

import numpy as np
import pytest
import yaml

from uvms_model.dynamics import Dynamics
from uvms_model.frames import rotation_from_rpy
from uvms_model.kinematics import Kinematics
from uvms_model.paths import config_dir, default_description_path
from uvms_model.scenario import ScenarioError, load_scenario, scenario_path


def test_initial_state_puts_the_ee_at_the_articles_pose_with_a_level_vehicle():
    scenario = load_scenario(scenario_path("paper_arc"))
    p_ee, R_ee = Kinematics(scenario.description).ee_pose(scenario.initial_state.q_pin)
    np.testing.assert_allclose(p_ee, [-0.90, 0.70, 0.0], atol=1e-12)
    np.testing.assert_allclose(R_ee, rotation_from_rpy(np.radians([139.0, 0.0, 90.0])), atol=1e-12)
    np.testing.assert_allclose(scenario.initial_state.rpy, 0.0, atol=1e-12)
    np.testing.assert_allclose(np.degrees(scenario.initial_state.q), [0.0, 45.0, 90.0])
    assert scenario.steps == 3000
    assert scenario.nominal_description().rigid_bodies[0].mass == pytest.approx(0.9 * 13.5)


def test_a_variant_extends_the_paper_scenario_and_replaces_only_what_it_states():
    base = load_scenario(scenario_path("paper_arc"))
    variant = load_scenario(scenario_path("paper_arc_double_current"))
    assert variant.current["velocity_ned_m_s"] == [0.4, 0.0, 0.0]
    assert variant.payload == base.payload
    assert variant.trajectory == base.trajectory
    line = load_scenario(scenario_path("straight_line"))
    assert dict(line.trajectory)["type"] == "line"
    assert "centre_m" not in line.trajectory  # the trajectory is replaced whole, not merged


def _write(tmp_path, edit):
    data = yaml.safe_load(scenario_path("paper_arc").read_text())
    edit(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("edit", "words"),
    [
        (lambda d: d.pop("timing"), ["timing", "missing"]),
        (lambda d: d["timing"].update(plant_step_s=0.003), ["plant_step_s", "divide"]),
        (lambda d: d["initial"].update(joint_positions_deg=[0, 200, 90]), ["joint_positions_deg"]),
        (lambda d: d["initial"].update(ee_position_m=[0, float("nan"), 0]), ["ee_position_m"]),
        (lambda d: d["model_error"].update(scale=1.5), ["model_error.scale"]),
        (lambda d: d["disturbances"]["payload"].update(mass_kg=-1), ["payload", "mass_kg"]),
        (lambda d: d.update(weather="calm"), ["weather", "unknown key"]),
    ],
)
def test_bad_scenarios_are_refused_naming_file_and_key(tmp_path, edit, words):
    path = _write(tmp_path, edit)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert str(path) in str(info.value)
    for word in words:
        assert word in str(info.value)


def test_extends_cycle_is_refused(tmp_path):
    (tmp_path / "a.yaml").write_text("extends: b\n")
    (tmp_path / "b.yaml").write_text("extends: a\n")
    with pytest.raises(ScenarioError, match="cycle"):
        load_scenario(tmp_path / "a.yaml")


@pytest.mark.parametrize("base", ["paper_arc", "paper_arc.yaml"])
def test_extends_falls_back_to_the_packaged_scenarios(tmp_path, base):
    path = tmp_path / "shorter.yaml"
    path.write_text(f"extends: {base}\nname: shorter\nduration_s: 5.0\n")
    scenario = load_scenario(path)
    paper = load_scenario(scenario_path("paper_arc"))
    assert scenario.name == "shorter" and scenario.duration_s == 5.0
    assert scenario.trajectory == paper.trajectory


def test_extends_prefers_a_base_beside_the_extending_file(tmp_path):
    data = yaml.safe_load(scenario_path("paper_arc").read_text())
    data["duration_s"] = 7.0
    (tmp_path / "paper_arc.yaml").write_text(yaml.safe_dump(data))
    (tmp_path / "variant.yaml").write_text("extends: paper_arc\nname: variant\n")
    assert load_scenario(tmp_path / "variant.yaml").duration_s == 7.0


def test_extends_of_a_missing_scenario_names_the_file(tmp_path):
    (tmp_path / "variant.yaml").write_text("extends: no_such_base\n")
    with pytest.raises(ScenarioError, match=r"no_such_base\.yaml: cannot read"):
        load_scenario(tmp_path / "variant.yaml")


def _copy_description(folder, name="my_vehicle"):
    """The default description pair copied into ``folder`` as <name>.yaml (URDF beside it)."""
    source = default_description_path()
    data = yaml.safe_load(source.read_text())
    (folder / data["urdf"]).write_text((source.parent / data["urdf"]).read_text())
    data["name"] = name
    (folder / f"{name}.yaml").write_text(yaml.safe_dump(data))


def test_description_is_found_beside_the_scenario_first(tmp_path):
    _copy_description(tmp_path)
    (tmp_path / "mine.yaml").write_text(
        "extends: paper_arc\nname: mine\ndescription: my_vehicle.yaml\n"
    )
    assert load_scenario(tmp_path / "mine.yaml").description.name == "my_vehicle"


def test_description_falls_back_to_config_description(tmp_path):
    (tmp_path / "mine.yaml").write_text(
        "extends: paper_arc\nname: mine\ndescription: bluerov2_heavy_rrr.yaml\n"
    )
    assert load_scenario(tmp_path / "mine.yaml").description.name == "bluerov2_heavy_rrr"


def test_a_missing_description_names_the_key_and_the_places_looked_in(tmp_path):
    (tmp_path / "mine.yaml").write_text("extends: paper_arc\nname: mine\ndescription: none.yaml\n")
    with pytest.raises(ScenarioError, match=r"mine.yaml: description: no file 'none.yaml' in"):
        load_scenario(tmp_path / "mine.yaml")


def test_thrusters_override_changes_only_what_it_names(tmp_path):
    (tmp_path / "weak.yaml").write_text(
        "extends: paper_arc\nname: weak\n"
        "thrusters:\n  - {name: t2_front_left, max_forward_n: 10.0}\n"
        "  - {name: t5_vertical_front_right, position_m: [0.1, 0.2, 0.0], direction: [0, 0, 1]}\n"
    )
    base = load_scenario(scenario_path("paper_arc")).description.thrusters
    weak = load_scenario(tmp_path / "weak.yaml").description.thrusters
    assert [t.name for t in weak] == [t.name for t in base]
    assert weak[1].u_max == 10.0 and weak[1].u_min == base[1].u_min
    np.testing.assert_array_equal(weak[1].position, base[1].position)
    np.testing.assert_allclose(weak[4].position, [0.1, 0.2, 0.0])
    np.testing.assert_array_equal(weak[4].direction, [0.0, 0.0, 1.0])
    for i in (0, 2, 3, 5, 6, 7):
        for field in ("position", "direction", "u_min", "u_max"):
            np.testing.assert_array_equal(getattr(weak[i], field), getattr(base[i], field))


def test_the_envelope_vehicle_without_roll_authority_has_a_rank_5_allocation():
    scenario = load_scenario(config_dir() / "scenarios" / "envelope" / "no_roll_authority.yaml")
    B = scenario.description.thruster_matrix
    assert np.linalg.matrix_rank(B) == 5
    np.testing.assert_allclose(B[3], 0.0, atol=1e-12)  # no roll moment
    assert (
        np.linalg.matrix_rank(
            load_scenario(scenario_path("paper_arc")).description.thruster_matrix
        )
        == 6
    )


@pytest.mark.parametrize(
    ("thrusters", "message"),
    [
        (
            "[{name: t9, max_forward_n: 10}]",
            r"mine\.yaml: thrusters\[0\]\.name: expected one of t1_front_right, .*, got 't9'",
        ),
        (
            "[{name: t1_front_right, direction: [1, 1, 0]}]",
            r"mine\.yaml: thrusters\[0\]\.direction: expected a unit vector, got norm 1\.4142",
        ),
        (
            "[{name: t1_front_right, max_forward_n: 0}]",
            r"mine\.yaml: thrusters\[0\]\.max_forward_n: expected a finite number > 0, got 0",
        ),
        (
            "[{name: t1_front_right}, {name: t2_front_left, thrust: 1}]",
            r"mine\.yaml: thrusters\[1\]: unknown key\(s\) \['thrust'\]",
        ),
        (
            "{name: t1_front_right}",
            r"mine\.yaml: thrusters: expected a non-empty list of mappings",
        ),
    ],
)
def test_bad_thruster_overrides_name_file_key_rule_and_value(tmp_path, thrusters, message):
    (tmp_path / "mine.yaml").write_text(
        f"extends: paper_arc\nname: mine\nthrusters: {thrusters}\n"
    )
    with pytest.raises(ScenarioError, match=message):
        load_scenario(tmp_path / "mine.yaml")


def test_the_vehicle_scenario_is_the_article_arc_with_the_description_as_the_model():
    """config/params/vehicle/ runs on vehicle_arc: a controller on hardware must not carry the
    simulation's deliberate 10 % model error."""
    vehicle, article = (load_scenario(scenario_path(n)) for n in ("vehicle_arc", "paper_arc"))
    state = vehicle.initial_state

    def mass_matrix(description):
        return Dynamics(description).terms(state.q_pin, state.zeta)[0]

    np.testing.assert_array_equal(
        mass_matrix(vehicle.nominal_description()), mass_matrix(vehicle.description)
    )
    assert not np.allclose(
        mass_matrix(article.nominal_description()), mass_matrix(article.description)
    )
    assert vehicle.control_rate_hz == article.control_rate_hz
    assert vehicle.trajectory == article.trajectory
