"""One set of run overrides (:mod:`mjswarm.experiments.overrides`): the same options on
``sim`` and ``sweep``, each reaching the mission that is flown."""

from __future__ import annotations

import argparse
import dataclasses
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mjswarm.cli.main import build_parser
from mjswarm.cli.options import overrides_from_args
from mjswarm.errors import ConfigError
from mjswarm.experiments.overrides import Overrides, world_from_text
from mjswarm.experiments.runs import prepare
from mjswarm.network.links import BernoulliLoss, DiskRange
from mjswarm.scene.builder import load_scene

#: one non-default value of every override on the command line
ARGV = (
    "--controller", "mpc", "--planner", "none", "--apf", "classic", "--physics", "realistic",
    "--turbulence", "0.5", "--safety", "on", "--airframe", "cf2",
    "--world", "spheres:count=3,seed=4,radius=0.5:0.75", "--delay", "50", "--loss", "0.1",
    "--comm-range", "30", "--perturb", "0.25",
)  # fmt: skip


def _subparser(name: str) -> argparse.ArgumentParser:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


def _options(parser: argparse.ArgumentParser) -> dict[str, tuple[Any, ...]]:
    """Each long option with what argparse does with it (choices, type, default)."""
    return {
        a.option_strings[-1]: (a.choices, a.type, a.default, a.metavar, a.help)
        for a in parser._actions
        if a.option_strings
    }


def test_sim_and_sweep_take_the_same_overrides() -> None:
    fields = [f.name for f in dataclasses.fields(Overrides) if f.metadata["option"].cli]
    wanted = {"--" + name.replace("_", "-") for name in fields}
    assert {"--physics", "--safety", "--turbulence", "--world", "--airframe"} <= wanted
    sim, sweep = _options(_subparser("sim")), _options(_subparser("sweep"))
    assert wanted <= sim.keys() and wanted <= sweep.keys()
    for flag in wanted:  # the same choices, types, defaults and help
        assert sim[flag] == sweep[flag], flag
    # and the same text gives the same overrides
    a = overrides_from_args(_subparser("sim").parse_args(["m.yaml", *ARGV]))
    b = overrides_from_args(_subparser("sweep").parse_args(["m.yaml", "--seeds", "0:2", *ARGV]))
    assert a == b
    assert a.given().keys() == set(fields)  # ARGV sets every override


def test_each_override_reaches_the_flown_mission(tiny_yaml: Path) -> None:
    import mjswarm

    plain = load_scene(tiny_yaml).mission
    ov = overrides_from_args(_subparser("sim").parse_args([str(tiny_yaml), *ARGV, "--seed", "7"]))
    scene = prepare(tiny_yaml, overrides=ov)
    m = scene.mission
    assert (m.controller, m.planner, m.apf_settings.field) == ("mpc", "none", "classic")
    assert m.physics.preset == "realistic"
    assert m.physics.aero is not None
    assert m.physics.aero.wind.turbulence.sigma == (0.5, 0.5, 0.5)
    assert m.safety.enabled is True
    assert m.drones.airframe == "cf2" and plain.drones.airframe == "paper"
    assert m.seed == 7
    assert (m.network.delay.mean, m.network.loss, m.network.range) == (
        0.05, BernoulliLoss(probability=0.1), DiskRange(radius=30.0)
    )  # fmt: skip
    assert plain.network.ideal
    # the world's spheres, written out among the obstacles by the perturbation
    assert m.world is None and "world" not in m.source
    own = len(plain.obstacles)
    assert len(m.obstacles) == own + 3
    assert all(ob.shape == "sphere" and 0.5 <= ob.radius <= 0.75 for ob in m.obstacles[own:])
    unperturbed = prepare(tiny_yaml, overrides=dataclasses.replace(ov, perturb=0.0)).mission
    assert unperturbed.world is not None
    assert (unperturbed.world.family, unperturbed.world.seed) == ("spheres", 4)
    moved = np.linalg.norm(m.drones.start - plain.drones.start, axis=1)
    assert 0 < moved.max() <= 0.25 + 1e-12  # perturbed, by at most --perturb
    # the model flown is the overridden one: its obstacle bodies and its airframe
    names = [scene.model.body(i).name for i in range(scene.model.nbody)]
    assert sum(n.startswith("obstacle") for n in names) == own + 3
    sim = mjswarm.Simulation(scene)
    assert sim.airframe.mass < 0.1  # a Crazyflie, not the paper's 3.2 kg
    assert sim.safety is not None
    sim.run(0.2)
    assert sim.time == pytest.approx(0.2)


def test_sweep_flies_each_seed_with_the_overrides(
    tiny_yaml: Path, monkeypatch: pytest.MonkeyPatch, cli_rc: Any
) -> None:
    import mjswarm.experiments.runs as runs

    seen: list[Overrides] = []
    real = runs.run_metrics

    def spy(scene: str, **kwargs: Any) -> dict[str, Any]:
        seen.append(kwargs["overrides"])
        return real(scene, **kwargs)

    monkeypatch.setattr(runs, "run_metrics", spy)
    argv = ("--physics", "realistic", "--turbulence", "0.5", "--safety", "on")
    rc = cli_rc("sweep", tiny_yaml, "--seeds", "3,5", "--workers", "1", "--duration", "0.2", *argv)
    assert rc == 0
    want = Overrides(physics="realistic", turbulence=0.5, safety=True)
    assert seen == [dataclasses.replace(want, seed=3), dataclasses.replace(want, seed=5)]


def test_old_keywords_and_overrides_agree(tiny_yaml: Path) -> None:
    a = prepare(tiny_yaml, seed=2, perturb=0.5, planner="none", apf="off", safety=False)
    ov = Overrides(seed=2, perturb=0.5, planner="none", apf="off", safety=False)
    b = prepare(tiny_yaml, overrides=ov)
    assert a.xml == b.xml
    for key in ("seed", "planner", "controller"):
        assert getattr(a.mission, key) == getattr(b.mission, key)
    assert a.mission.apf_settings == b.mission.apf_settings
    assert a.mission.safety == b.mission.safety
    np.testing.assert_array_equal(a.mission.drones.start, b.mission.drones.start)
    # a keyword wins over the same field of overrides
    assert prepare(tiny_yaml, planner="paper", overrides=ov).mission.planner == "paper"


def test_overrides_pickle_for_the_workers() -> None:
    ov = Overrides(world="forest:density=0.1,radius=0.2:0.3", seed=3, safety=False)
    assert ov.world == {"family": "forest", "density": 0.1, "radius": [0.2, 0.3]}
    assert pickle.loads(pickle.dumps(ov)) == ov


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "expected FAMILY"),
        ("forest:density", "expected KEY=VALUE"),
        ("forest:seed=1,seed=2", "repeated"),
        ("for est", "expected FAMILY"),
    ],
)
def test_bad_world_text_is_one_line(text: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message) as err:
        world_from_text(text)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "values", [{"perturb": -1.0}, {"turbulence": float("nan")}, {"seed": -2}, {"safety": "on"}]
)
def test_bad_values_are_refused(values: dict[str, Any]) -> None:
    with pytest.raises(ConfigError, match=next(iter(values))):
        Overrides(**values)


def test_the_envs_take_the_same_overrides(tiny_yaml: Path) -> None:
    pytest.importorskip("gymnasium")
    pytest.importorskip("pettingzoo")
    import mjswarm.envs

    ov = Overrides(world="spheres:count=2,seed=1,radius=0.5:0.5", planner="none")
    env = mjswarm.envs.parallel_env(tiny_yaml, overrides=ov)
    mission = env.core.mission
    assert mission.planner == "none" and len(mission.obstacles) == 4
    assert [ob.radius for ob in mission.obstacles[2:]] == [0.5, 0.5]
    env.reset(seed=0)
    env.close()
    gym = mjswarm.envs.formation_env(tiny_yaml, overrides=Overrides(apf="off"))
    assert gym.core.mission.apf_settings.field == "off"
    gym.close()


def test_world_text_reads_numbers_words_and_ranges() -> None:
    got = world_from_text(" forest : density=1e-3, moving=off ,radius=0.2:0.5,trunks=4,seed=3")
    assert got == {
        "family": "forest",
        "density": 0.001,
        "moving": False,
        "radius": [0.2, 0.5],
        "trunks": 4,
        "seed": 3,
    }
    assert isinstance(got["trunks"], int) and isinstance(got["density"], float)
    assert world_from_text("wall") == {"family": "wall"}


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("--airframe", "brick"), r"--airframe: drones\.airframe: unknown value 'brick'; valid: "),
        (("--world", "forest:density=-1"), r"--world: world\.density: must be >= 0"),
        (("--physics", "ideal", "--turbulence", "1"), r"physics\.wind: the wind acts through"),
    ],
)
def test_a_bad_override_is_one_line_and_exit_2_on_sim_and_sweep(
    argv: tuple[str, ...], message: str, tiny_yaml: Path, cli: Any
) -> None:
    import re

    for command in (("sim", tiny_yaml), ("sweep", tiny_yaml, "--seeds", "0:2", "--workers", "1")):
        rc, out, err = cli(*command, *argv, "--duration", "0.1")
        assert rc == 2 and out == "", (command, err)
        assert len(err.strip().splitlines()) == 1 and re.search(message, err), err
