"""Scenes from Python: Flyer / Flight properties, and errors carrying the CLI's located messages."""

import numpy as np
import pytest

import wingfarm
from conftest import EAGLE_BIRD, EAGLE_CRUISE, REPO


def test_flyer_and_flight_describe_the_eagle(cli_json):
    flyer = wingfarm.Flyer.load(EAGLE_BIRD)
    flight = wingfarm.Flight.load(EAGLE_CRUISE)
    summary = cli_json("check", EAGLE_BIRD)
    assert flyer.dofs == flight.dofs == summary["nv"] and flyer.nq == summary["nq"]
    assert flyer.mass == flight.mass == summary["total_mass"]
    assert flyer.joint_names == flight.joint_names
    assert flyer.joint_names == [j["name"] for j in summary["joints"] if j["type"] != "fixed"]
    assert flyer.has_aero and flyer.has_wingbeat
    assert flyer.columns[0] == "time" and len(flyer.columns) == 1 + flyer.nq + flyer.dofs
    assert flight.dt == 0.001 and flight.integrator == "rk4"
    assert flight.initial_q.shape == (flyer.nq,) and flight.initial_v.shape == (flyer.dofs,)
    x = flight.start_params()
    assert x.shape == (27,) and np.all((0 <= x) & (x <= 1))
    assert len(wingfarm.PARAM_NAMES) == 27 and wingfarm.PARAM_NAMES[24] == "duration"
    assert flight.wingbeat_duration(np.array([0.0, 1.0])).tolist() == [
        flyer.wingbeat_duration(0.0),
        flyer.wingbeat_duration(1.0),
    ]


def _bad_flight(tmp_path):
    text = EAGLE_CRUISE.read_text().replace('bird = "../birds/eagle.toml"', f'bird = "{EAGLE_BIRD}"')
    text = text.replace("dt = 0.001", "dt = 0.001\nwingspan = 2.0")
    bad = tmp_path / "bad_flight.toml"
    bad.write_text(text)
    return bad


def test_bad_key_raises_the_clis_message(tmp_path, cli):
    bad = _bad_flight(tmp_path)
    p = cli("evaluate", bad, check=False)
    assert p.returncode == 2
    with pytest.raises(wingfarm.SceneError) as e:
        wingfarm.Flight.load(bad)
    assert f"error: {e.value}" == p.stderr.strip()
    assert (e.value.file, e.value.key) == (str(bad), "wingspan")
    assert e.value.line == 7 and e.value.column >= 1
    assert str(e.value) == f"{e.value.file}:{e.value.line}:{e.value.column}: wingspan: {e.value.message}"
    # The same error from every entry point that takes a flight path.
    for call in (lambda: wingfarm.Farm(bad, backend="cpu"), lambda: wingfarm.simulate(bad, 0.01)):
        with pytest.raises(wingfarm.SceneError) as again:
            call()
        assert str(again.value) == str(e.value)


def test_bad_bird_value_raises_the_clis_message(tmp_path, cli):
    bad = tmp_path / "bad_bird.toml"
    bad.write_text(EAGLE_BIRD.read_text().replace("mass = 3.182", "mass = -3.182", 1))
    p = cli("check", bad, check=False)
    assert p.returncode == 2
    with pytest.raises(wingfarm.SceneError) as e:
        wingfarm.Flyer.load(bad)
    assert f"error: {e.value}" == p.stderr.strip()
    assert "mass" in e.value.key


def test_bad_arguments_are_value_errors():
    farm = wingfarm.Farm(EAGLE_CRUISE, backend="cpu")
    with pytest.raises(ValueError, match=r"shape \(N, 27\)"):
        farm.evaluate(np.zeros((2, 26)))
    with pytest.raises(ValueError, match="backend must be"):
        wingfarm.Farm(EAGLE_CRUISE, backend="tpu")
    with pytest.raises(ValueError, match="outside"):
        wingfarm.verify(EAGLE_CRUISE, np.full(27, 1.5))
    with pytest.raises(ValueError, match="needs dt"):
        wingfarm.simulate(EAGLE_BIRD, 0.01)
    with pytest.raises(ValueError, match="integrator"):
        wingfarm.simulate(EAGLE_CRUISE, 0.01, integrator="rk45")
    with pytest.raises(ValueError, match="at most 10000000"):
        wingfarm.simulate(EAGLE_CRUISE, 1e30)
    with pytest.raises(wingfarm.SceneError, match="cannot read"):
        wingfarm.Flight.load(REPO / "no_such_flight.toml")
