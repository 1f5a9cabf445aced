"""The swarms on the quadrotor plant (issue 20): ch. 6's safety bound and formation error of
the thesis' order when the NMPC's model no longer matches what it flies, the measurements a
drone would take, and the keys a plant kind does not take."""

import numpy as np
import pytest

from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR

SHORT = ("path.laps=0.2",)  # a fifth of experiment C's figure-eight (15 s)


def run(name: str, *sets: str):
    sc = load_scenario(EXPERIMENTS_DIR / f"{name}.toml", list(sets))
    runner = runner_for(sc)
    result = runner.build(sc).run()
    return sc, result, runner.metrics(sc, result)


@pytest.mark.parametrize("experiment", ["A", "B", "C"])
@pytest.mark.parametrize("eps", [0.0, 0.2])
def test_ch6_on_the_quadrotor_keeps_d_safe_and_an_rmse_of_the_thesis_order(experiment, eps):
    """Sec. 6.6: on the rigid body under its 120 Hz loop (the thesis flew a physics simulator)
    no pair comes closer than d_safe at eps <= 0.2 (zero tolerance), and the formation RMSE at
    eps = 0 is of Table 6.4's order, 0.13-0.30 m: within half its lowest and twice its
    highest value."""
    sc, _, m = run(f"ch6_exp{experiment}_n5", 'plant.kind="quadrotor"', f"comm.epsilon={eps}")
    assert m["min_distance_m"] >= sc.nmpc.d_safe_m
    if eps == 0.0:
        assert 0.065 <= m["formation_rmse_m"] <= 0.60


def test_the_quadrotor_is_not_the_model_but_close_to_it():
    """The same mission on both plants: the positions differ (the lag and attitude dynamics the
    NMPC does not predict), by less than a formation slot (2.5 m) at every step."""
    _, model, _ = run("ch6_expC_n5", *SHORT)
    _, quad, _ = run("ch6_expC_n5", *SHORT, 'plant.kind="quadrotor"')
    gap = np.linalg.norm(model.positions - quad.positions, axis=-1)
    assert gap.max() > 1e-3
    assert gap.max() < 2.5


def test_measurement_noise_is_seeded_and_changes_what_the_agents_fly():
    """sensors.position_noise_m: a run repeats with its seed and differs from the exact run
    (the noise of each step is drawn from (seed, step), `tests/unit` checks its spread)."""
    sets = (*SHORT, "sensors.position_noise_m=0.05")
    _, exact, _ = run("ch6_expC_n5", *SHORT)
    _, a, _ = run("ch6_expC_n5", *sets)
    _, b, _ = run("ch6_expC_n5", *sets)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, exact.positions)


@pytest.mark.parametrize(
    ("sets", "words"),
    [
        (["plant.gust_std_n=0.01"], ("plant.gust_std_n", '"quadrotor"')),
        (["plant.mass_kg=0.03"], ("plant.mass_kg", '"quadrotor"')),
        (['plant.kind="quadrotor"', "plant.thrust_to_weight=0.9"], ("plant.thrust_to_weight",)),
        (['plant.kind="quadrotor"', "plant.command_delay_steps=2"], ("plant.command_delay_steps",)),
        (['plant.kind="crazyflie"'], ("plant.kind",)),
        (["sensors.position_noise_m=-1"], ("sensors.position_noise_m",)),
    ],
)
def test_plant_keys_a_kind_does_not_take_are_refused(refuses, tmp_path, sets, words):
    for command in ("validate", "run"):
        refuses(command, "ch6_expA_n5", sets, words, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ch4_sine_n5", "ch5_rect_n6", "ch7_grid_n9"])
def test_the_other_swarms_fly_on_the_quadrotor_and_keep_their_claims(name):
    """Ch. 4 and 7: the mission completes with no coverage gap; ch. 5 covers >= 99 % of the
    rectangle. (Ch. 4/5's 2 R_safe = 4 m is not kept on this plant: `mascot reproduce
    quadrotor`, docs/results.md.)"""
    _, _, m = run(name, 'plant.kind="quadrotor"')
    assert m["mission_complete"]
    if name == "ch5_rect_n6":
        assert m["coverage_pct"] >= 99.0
    else:
        assert m["coverage_gap_time_s"] == 0.0


def test_a_study_with_set_is_not_published(mascot_here, tmp_path):
    """`reproduce --set` changes every run (e.g. the plant); --docs publishes the shipped study
    only, so the two together are refused before any run."""
    proc = mascot_here(
        "reproduce", "quadrotor", "--set", 'plant.kind="quadrotor"', "--docs", "docs", cwd=tmp_path
    )
    assert proc.returncode == 2
    assert "--docs" in proc.stderr and "--set" in proc.stderr
    assert not any(tmp_path.iterdir())
