"""The crazyflow plant (`plant.kind = "crazyflow"`, the extra `mascot[crazyflow]`): the thesis'
velocity stages on crazyflow's physics and attitude loop. Skipped without the extra, but for
the error a scenario gets then."""

import importlib.util

import numpy as np
import pytest

from mascot.errors import ConfigError
from mascot.models.dynamics import DoubleIntegrator, VelocityLag
from mascot.run.registry import runner_for
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR

needs_crazyflow = pytest.mark.skipif(
    importlib.util.find_spec("crazyflow") is None, reason="needs the extra mascot[crazyflow]"
)


def test_without_the_extra_a_scenario_is_refused_naming_the_key_and_the_install(monkeypatch):
    import mascot.runtime.crazyflow as cf

    def missing():
        raise ImportError(cf.EXTRA_HINT)

    monkeypatch.setattr(cf, "require_crazyflow", missing)
    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expA_n5.toml", ['plant.kind="crazyflow"'])
    with pytest.raises(ConfigError, match=r"plant.kind: .*pip install 'mascot\[crazyflow\]'"):
        runner_for(sc).check(sc)


@needs_crazyflow
def test_crazyflow_hovers_tracks_a_velocity_and_reports_the_models_coordinates():
    """Two drones from hover: a zero command keeps them within 5 cm for 1 s; 0.5 m/s along x
    and 0.3 m/s up are reached within 10 % after 1.5 s (the lag tau = 0.3 s: 99 % by then);
    the state is (p, v) of the lag model; a reset is back at the start."""
    from mascot.controllers.low_level import LowLevelGains
    from mascot.models.quadrotor import QuadrotorParams
    from mascot.runtime.crazyflow import CrazyflowPlant

    model = VelocityLag(ts=0.1, tau=0.3)
    x0 = np.array([[0.0, 0.0, 5.0, 0, 0, 0], [3.0, 0.0, 5.0, 0, 0, 0]])
    plant = CrazyflowPlant(model, x0, ts=0.1, params=QuadrotorParams(), gains=LowLevelGains())
    for _ in range(10):
        plant.actuate(np.zeros((2, 3)))
    assert np.abs(plant.positions - x0[:, :3]).max() < 0.05
    u = np.array([[0.5, 0.0, 0.3]] * 2)
    for _ in range(15):
        plant.actuate(u)
    assert np.abs(plant.velocities - u).max() <= 0.1 * 0.5
    np.testing.assert_array_equal(plant.state, np.hstack([plant.positions, plant.velocities]))
    plant.reset()
    np.testing.assert_array_equal(plant.positions, x0[:, :3])


@needs_crazyflow
def test_crazyflow_takes_ch7s_accelerations_at_its_rate():
    """Ch. 7 commands accelerations at 100 Hz: 0.5 m/s^2 along x for 2 s speeds the drone up
    along x only, to below the drag-free a t = 1 m/s (crazyflow's model has drag, 0.53 m/s^2
    per m/s at 28 g, which (7.1) does not) but more than half of it."""
    from mascot.controllers.low_level import LowLevelGains
    from mascot.models.quadrotor import QuadrotorParams
    from mascot.runtime.crazyflow import CrazyflowPlant

    x0 = np.array([[0.0, 0.0, 5.0, 0, 0, 0]])
    plant = CrazyflowPlant(
        DoubleIntegrator(ts=0.01), x0, ts=0.01, params=QuadrotorParams(), gains=LowLevelGains()
    )
    assert (plant.ticks, plant.physics_per_tick) == (2, 3)
    for _ in range(200):
        plant.actuate(np.array([[0.5, 0.0, 0.0]]))
    vx, vy, vz = plant.velocities[0]
    assert 0.5 < vx < 1.0
    assert abs(vy) < 0.02 and abs(vz) < 0.02


@needs_crazyflow
@pytest.mark.slow
def test_ch6_on_crazyflow_keeps_d_safe_and_an_rmse_of_the_thesis_order():
    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expA_n5.toml", ['plant.kind="crazyflow"'])
    runner = runner_for(sc)
    result = runner.build(sc).run()
    m = runner.metrics(sc, result)
    assert m["min_distance_m"] >= sc.nmpc.d_safe_m
    assert 0.065 <= m["formation_rmse_m"] <= 0.60
