"""Scenes: loaded from files and strings, keys changed by their dotted names, refused as the
command line refuses them."""

import pytest

import leidenfrost as lf
from conftest import SCENES

FIG1A = SCENES / "fig1a.toml"


def test_a_scene_file_loads_with_its_values_and_defaults():
    s = lf.Scene.load(FIG1A)
    assert s.sphere_count == 5 and s.duration == 20.0
    assert s.get("plate.radius") == 0.15
    assert s.get("kicks.fraction") == lf.Scene.from_toml(FIG1A.read_text()).get("kicks.fraction")
    assert s.track_interval == pytest.approx(1 / 120, rel=0, abs=1e-15)
    with pytest.raises(KeyError):
        s.get("plate.nothing")


def test_set_changes_a_key_by_its_dotted_name_and_chains():
    s = lf.Scene.load(FIG1A)
    assert s.set("kicks.fraction", 0.3).set("duration", 2.0) is s
    assert s.get("kicks.fraction") == 0.3 and s.duration == 2.0
    assert s.changed == ["kicks.fraction", "duration"]
    assert "fraction = 0.3" in s.to_toml()
    # A table that the file does not have is made.
    s.set("model.n", 51)
    assert s.get("model.n") == 51
    c = s.copy().set("seed", 9)
    assert c.get("seed") == 9 and s.get("seed") == 1


def test_a_bad_value_in_a_file_is_the_command_lines_message(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(FIG1A.read_text().replace("radius = 0.15", "radius = -0.15"))
    with pytest.raises(lf.SceneError) as e:
        lf.Scene.load(bad)
    p = cli("run", bad, "--duration", "0.01", check=False)
    assert p.returncode == 2
    assert str(e.value) == p.stderr.strip().removeprefix("error: ")
    assert "line 13: plate.radius" in str(e.value) and "accepted range" in str(e.value)


def test_set_refuses_as_a_plan_does_and_leaves_the_scene(cli, tmp_path):
    s = lf.Scene.load(FIG1A)
    with pytest.raises(lf.SceneError) as e:
        s.set("kicks.fraction", 11.0)
    msg = str(e.value)
    assert msg.startswith(f"invalid {FIG1A} set kicks.fraction = 11: accepted range is ")
    # The range is the scene file's: the same words as the command line's for the same value.
    bad = tmp_path / "bad.toml"
    bad.write_text(FIG1A.read_text() + "\n[kicks]\nfraction = 11.0\n")
    p = cli("run", bad, check=False)
    assert p.returncode == 2
    assert msg.split("accepted range is ")[1] == p.stderr.strip().split("accepted range is ")[1]
    assert s.get("kicks.fraction") != 11.0 and s.changed == []
    with pytest.raises(lf.SceneError, match="kicks.fractoin"):
        s.set("kicks.fractoin", 0.1)
    with pytest.raises(lf.SceneError, match="duration"):
        s.set("duration.x", 1)
    with pytest.raises(lf.SceneError, match="None"):
        s.set("seed", None)
    with pytest.raises(ValueError):
        s.set("spawn.count", -3)


def test_a_scene_from_a_string_names_its_source():
    with pytest.raises(lf.SceneError, match=r"^invalid mine line 1: duration = -1"):
        lf.Scene.from_toml("duration = -1.0\n[[spheres]]\nposition = [0, 0, 0.01]\n", "mine")
    with pytest.raises(lf.SceneError, match="<string> line 1"):
        lf.Scene.from_toml("duration = = 1")


def test_a_missing_file_is_a_file_not_found_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.toml"):
        lf.Scene.load(tmp_path / "nothing.toml")
