"""tether.Case: the command line's key table, parser and validation, from Python."""
import math

import pytest

import tether
from conftest import case_path


def cli_error(cli, *args):
    """The message of `tether simulate ARGS`, which must refuse them with status 2."""
    p = cli("simulate", *args, "-o", "/nonexistent/never.h5", check=False)
    assert p.returncode == 2, p.stderr
    prefix = "tether simulate: error: "
    assert p.stderr.startswith(prefix)
    return p.stderr[len(prefix):].strip()


def test_defaults_are_the_key_table_defaults():
    case = tether.Case()
    for name, key in tether.keys().items():
        assert case[name] == key.value(key.default), name
    assert case["model.type"] == "full" and case["model.nodes"] == 20
    assert case["environment.j2"] is False


def test_dict_keywords_and_file_agree():
    a = tether.Case({"orbit.eccentricity": 0.1, "model.type": "reduced"})
    b = tether.Case(orbit_eccentricity=0.1, model_type="reduced")
    assert a == b and a["orbit.eccentricity"] == 0.1 and a["orbit_eccentricity"] == 0.1
    fig04 = tether.Case(case_path("fig04_free_oscillation.ini"))
    assert fig04["initial.pitch_rate"] == 5e-5 and fig04["output.duration"] == 10980.0


def test_overrides_beat_the_file_and_keywords_beat_the_dict():
    c = tether.Case(case_path("fig04_free_oscillation.ini"), {"initial.pitch_rate": 1e-5, "output.interval": 2},
                    output_interval=5)
    assert c["initial.pitch_rate"] == 1e-5 and c["output.interval"] == 5.0
    assert c.replace(initial_pitch_rate=2e-5)["initial.pitch_rate"] == 2e-5
    assert c["initial.pitch_rate"] == 1e-5  # a Case is immutable
    assert c.arguments()[0].endswith("fig04_free_oscillation.ini")


def test_values_round_trip_exactly():
    x = 0.020943951023931952  # pi/150, as in fig14_bifurcation.ini
    assert tether.Case(initial_pitch=x)["initial.pitch"] == x
    assert tether.Case(initial_pitch=math.pi)["initial.pitch"] == math.pi
    assert tether.Case(environment_drag=True)["environment.drag"] is True
    assert tether.Case(analysis_values=[0.0, 0.1, 0.3])["analysis.values"] == [0.0, 0.1, 0.3]


@pytest.mark.parametrize("key, value, text", [
    ("orbit.eccentricity", 1.2, "1.2"),
    ("model.nodes", 0, "0"),
    ("integrator.stepper", "euler", "euler"),
    ("satellites.sub_mass", -5.0, "-5.0"),
    ("output.interval", float("nan"), "nan"),
])
def test_a_bad_value_raises_the_command_lines_message(cli, key, value, text):
    with pytest.raises(ValueError) as e:
        tether.Case({key: value})
    message = str(e.value)
    assert message == cli_error(cli, f"--{key}={text}")
    assert key in message and text in message


def test_the_eccentricity_message_names_key_value_and_range():
    with pytest.raises(ValueError, match=r"orbit\.eccentricity = 1\.2 is not allowed: expected a number in \[0, 1\)"):
        tether.Case(orbit_eccentricity=1.2)


def test_an_unknown_key_raises_the_command_lines_message(cli):
    with pytest.raises(ValueError) as e:
        tether.Case({"orbit.nonsense": 1})
    assert str(e.value) == cli_error(cli, "--orbit.nonsense=1")
    # not a case key: never one of the command line's own flags
    with pytest.raises(ValueError, match="unknown key"):
        tether.Case({"force": True})


def test_cross_key_validation_and_case_files(cli, tmp_path):
    with pytest.raises(ValueError) as e:  # a perigee below 100 km
        tether.Case(orbit_perigee_altitude=50e3)
    assert str(e.value) == cli_error(cli, "--orbit.perigee_altitude=50000.0")
    with pytest.raises(ValueError, match="does not exist"):
        tether.Case(str(tmp_path / "missing.ini"))
    bad = tmp_path / "bad.ini"
    bad.write_text("[orbit]\neccentricity = 2\n")
    with pytest.raises(ValueError) as e:
        tether.Case(bad)
    assert str(e.value) == cli_error(cli, str(bad))
