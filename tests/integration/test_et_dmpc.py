"""Ch. 6 missions end to end (systems.et_dmpc): the protocol's guarantees, determinism, the
agent boundary, the traffic count, and the safety and velocity bounds the thesis states."""

import dataclasses

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st

from mascot.errors import ConfigError
from mascot.planners.trajectories import lawnmower_lanes
from mascot.run.scenarios import load_scenario
from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.systems.et_dmpc.build import (
    build_mission,
    check_scenario,
    initial_states,
    leader_reference,
)
from mascot.systems.et_dmpc.metrics import et_dmpc_metrics, min_distance_over_time

# A short mission: a tenth of the figure-eight (7 s of flight) with N = 3.
SHORT = ('path.kind="figure_eight"', "path.laps=0.1", "swarm.n_agents=3")
PLAN_BYTES = 8 + 2 + 20 * 6 * 8  # header, length, H_P x 6 f8: the 6 x H_P floats of Sec. 6.5.2


def run(name: str, *sets: str):
    sc = load_scenario(EXPERIMENTS_DIR / f"{name}.toml", list(sets))
    return sc, build_mission(sc).run()


def test_eps_zero_is_the_time_triggered_baseline():
    """Sec. 6.5.3.2: eps = 0 recovers TT-DMPC, closed loop and message count alike."""
    _, event = run("ch6_expB_n5", *SHORT, "comm.epsilon=0")
    _, timed = run("ch6_expB_n5", *SHORT, 'comm.protocol="time"')
    np.testing.assert_array_equal(event.positions, timed.positions)
    assert event.broadcast.all() and timed.broadcast.all()
    np.testing.assert_array_equal(event.bytes_sent, timed.bytes_sent)
    assert event.exchange_rounds[0] == 2 and (event.exchange_rounds[1:] == 1).all()


def test_a_seeded_run_is_deterministic_and_the_seed_matters():
    _, a = run("ch6_expA_n5", *SHORT, "seed=3")
    _, b = run("ch6_expA_n5", *SHORT, "seed=3")
    _, c = run("ch6_expA_n5", *SHORT, "seed=4")
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.broadcast, b.broadcast)
    assert np.abs(a.positions[0] - c.positions[0]).max() > 0.01


def test_traffic_is_one_plan_message_per_broadcast():
    """Plus each agent's announcement at the first step (its state held as a plan)."""
    _, r = run("ch6_expB_n5", *SHORT)
    np.testing.assert_array_equal(r.messages_sent, r.broadcast.sum(axis=0) + 1)
    np.testing.assert_array_equal(r.bytes_sent, PLAN_BYTES * r.messages_sent)
    m = et_dmpc_metrics(r)
    assert m["comm_rate_rho"] == pytest.approx(
        (r.messages_sent.sum() - r.n_agents) / r.broadcast.size
    )


def test_t_max_bounds_how_stale_shared_knowledge_gets():
    """A swarm starting in formation behind a leader that barely moves: its plans hardly
    change, so no event fires; the mandatory broadcast (6.16) still comes every T_max + 1
    steps, never later."""
    _, r = run(
        "ch6_expB_n5",
        'path.kind="figure_eight"',
        "path.speed_mps=0.01",
        "path.laps=0.002",
        "swarm.initial_jitter_m=0",
        'comm.deviation="absolute"',  # relative to a hovering plan, any change is large
        "comm.epsilon=0.3",
    )
    for i in range(r.n_agents):
        gaps = np.diff(np.flatnonzero(r.broadcast[:, i]))
        assert gaps.max() <= 21 and (gaps == 21).any()


@pytest.mark.parametrize(
    ("name", "sets"),
    [
        ("ch6_expA_n5", ("comm.epsilon=0.2",)),
        ("ch6_expB_n5", ("comm.epsilon=0.2",)),
        ("ch6_expC_n5", ("comm.epsilon=0.2", "swarm.n_agents=8")),
        ("ch6_expA_n5", ("comm.epsilon=0.2", "comm.loss=0.2", "comm.delay_steps=1")),
        # Two drones start 2.0 m apart: before the first step's announcements they closed in
        # to 1.96 m (nobody knew anyone at the first solve).
        (
            "ch6_expA_n5",
            ('path.kind="figure_eight"', "path.laps=0.05", "swarm.n_agents=8", "seed=49"),
        ),  # fmt: skip
    ],
    ids=["A-eps0.2", "B-eps0.2", "C-N8-eps0.2", "A-loss0.2-delay1", "A-N8-start"],
)
def test_no_agent_comes_closer_than_d_safe_or_exceeds_v_max(name, sets):
    """Sec. 6.6.9: d_min >= d_safe = 2 m in every run at eps <= 0.2 (zero tolerance), and
    |u|_inf <= v_max (6.7d), over whole missions."""
    sc, r = run(name, *sets)
    assert min_distance_over_time(r).min() >= sc.nmpc.d_safe_m
    assert np.abs(r.inputs).max() <= sc.nmpc.v_max_mps
    assert not r.solver_failed.any()


def test_lost_plans_are_counted_and_the_last_one_received_is_kept():
    _, r = run("ch6_expB_n5", *SHORT, "comm.loss=0.3", "comm.epsilon=0")
    assert r.messages_lost.sum() > 0
    # Every broadcast (and the first step's announcement) costs its sender, lost or not.
    np.testing.assert_array_equal(r.bytes_sent, PLAN_BYTES * (r.broadcast.sum(axis=0) + 1))


CH6_SWEEP = """kind = "sweep"
name = "eps"
base = "ch6_expB_n5"
seed = 1
seeds = 2
metrics = ["comm_rate_rho", "formation_rmse_m", "min_distance_m"]

[set]
path.kind = "figure_eight"
path.laps = 0.1
swarm.n_agents = 3

[vary]
comm.epsilon = [0.0, 0.2]
"""


def test_a_ch6_sweep_aggregates_and_resumes(mascot, tmp_path):
    """The Monte Carlo engine on the ch. 6 system: mean and std of rho per point, seeds that
    differ within a point, and --resume reusing every stored run."""
    import json

    path = tmp_path / "eps.toml"
    path.write_text(CH6_SWEEP)
    args = ("sweep", path, "--out", "s", "--quiet", "--jobs", "2")
    assert mascot(*args, cwd=tmp_path).returncode == 0
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    rho = [p["metrics"]["comm_rate_rho"]["mean"] for p in summary["points"]]
    assert rho[0] == 1.0 and rho[1] < 0.6
    runs = sorted((tmp_path / "s" / "runs").glob("p0_run*/metrics.json"))
    rmse = [json.loads(p.read_text())["formation_rmse_m"] for p in runs]
    assert len(rmse) == 2 and rmse[0] != rmse[1]  # each run its own start
    proc = mascot(*args, "--resume", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "s" / "summary.json").read_text())["reused"] == 4


@pytest.mark.parametrize(
    ("name", "atol_m"), [("ch6_expB_n5", 0.005), ("ch6_expA_n5", 0.02)], ids=["standard", "bw"]
)
def test_rti_flies_the_closed_loop_of_the_converged_nmpc(name, atol_m):
    """One SQP iteration per step (rti) against IPOPT to convergence (exact), time-triggered
    so both see the same plans: with the standard cost the NLP is a QP while no collision
    constraint binds, and the loops agree to millimetres; the bandwidth-aware hinge (6.11) is
    not quadratic, so the RTI trails the converged solution by up to centimetres - small next
    to the 2.5 m spacing and the 0.1-0.2 m formation RMSE."""
    runs = {
        b: run(name, *SHORT, "comm.epsilon=0", f'nmpc.backend="{b}"')[1] for b in ("rti", "exact")
    }
    assert not runs["exact"].solver_failed.any()
    np.testing.assert_allclose(runs["rti"].positions, runs["exact"].positions, atol=atol_m)


TRAPEZOID = [[0, 0], [24, 0], [18, 20], [6, 20]]
PENTAGON = [[0, 0], [20, 0], [20, 14], [10, 22], [0, 14]]


def polygon_set(vertices) -> str:
    return f"area.vertices={vertices}".replace(" ", "")


@pytest.mark.parametrize(
    ("vertices", "lanes"),
    [(TRAPEZOID, [[5, 3, 21], [15, 18, 6]]), (PENTAGON, [[5, 0, 20], [15, 12.5, 7.5]])],
    ids=["trapezoid", "pentagon"],
)
def test_a_lawnmower_over_a_polygon_keeps_its_lanes_inside_and_flies(vertices, lanes):
    """Each lane is the chord of the area shrunk by path.margin_m above and below it: every
    reference point's vertical segment of half-length margin lies in the polygon; the swarm
    flies it as it flies the rectangle."""
    sets = (
        polygon_set(vertices),
        "path.speed_mps=1.0",
        "swarm.n_agents=3",
        "path.lane_spacing_m=10",
    )
    sc, r = run("ch6_expB_n5", *sets)
    margin = sc.path.margin_m
    np.testing.assert_allclose(
        lawnmower_lanes(sc.area.vertices_array, lane_spacing=10.0, margin=margin), lanes
    )
    area = shapely.Polygon(vertices)
    xy = r.reference[:, :2]
    probes = shapely.linestrings(np.stack([xy - [0, margin - 1e-6], xy + [0, margin - 1e-6]], 1))
    assert shapely.covers(area, probes).all()
    np.testing.assert_array_equal(r.area_vertices, sc.area.vertices_array)
    # It flies: the leader ends on the reference's end, nobody too close, no failed solve.
    assert np.linalg.norm(r.positions[-1, 0, :2] - xy[-1]) < 0.2
    assert min_distance_over_time(r).min() >= sc.nmpc.d_safe_m
    assert not r.solver_failed.any()


def test_the_rectangle_as_vertices_is_the_shorthand():
    square = polygon_set([[0, 0], [20, 0], [20, 20], [0, 20]])
    for name in ("ch6_expA_n5", "ch6_expC_n5"):
        t = np.linspace(0.0, 80.0, 801)
        shorthand = load_scenario(EXPERIMENTS_DIR / f"{name}.toml")
        polygon = load_scenario(EXPERIMENTS_DIR / f"{name}.toml", [square])
        np.testing.assert_array_equal(
            leader_reference(shorthand).positions(t), leader_reference(polygon).positions(t)
        )


def test_a_trace_written_with_the_width_and_height_reads_as_the_rectangle(tmp_path):
    from mascot.systems.et_dmpc.result import EtDmpcResult

    _, r = run("ch6_expB_n5", *SHORT)
    r.save(tmp_path / "new.npz")
    with np.load(tmp_path / "new.npz") as data:
        old = {k: data[k] for k in data.files if k != "area_vertices"}
    np.savez(tmp_path / "old.npz", **old, area=np.array([20.0, 20.0]))
    read = EtDmpcResult.read(tmp_path / "old.npz")
    np.testing.assert_array_equal(read.area_vertices, [[0, 0], [20, 0], [20, 20], [0, 20]])
    np.testing.assert_array_equal(read.positions, r.positions)


@pytest.mark.parametrize(
    ("vertices", "sets", "words"),
    [
        # A notch from the right between y = 8 and 18: the first lane (y = 5) is cut in two.
        (
            [[0, 0], [40, 0], [40, 30], [25, 30], [25, 8], [15, 8], [15, 30], [0, 30]],
            (),
            ("2 pieces",),
        ),
        # Lanes at y = 5 and 25 are whole, the lane change along x = 30 crosses the notch.
        (
            [[0, 0], [30, 0], [30, 12], [10, 12], [10, 18], [30, 18], [30, 30], [0, 30]],
            ("path.lane_spacing_m=20",),
            ("leaves the area", "(30, 7.05)"),
        ),
        ([[0, 0], [20, 0], [10, 10]], (), ("no length", "path.lane_spacing_m")),
    ],
    ids=["lane-in-two-pieces", "lane-change-outside", "too-small"],
)
def test_a_polygon_the_lanes_do_not_fit_is_refused(vertices, sets, words):
    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expA_n5.toml", [polygon_set(vertices), *sets])
    with pytest.raises(ConfigError) as err:
        check_scenario(sc)
    assert str(err.value).startswith("area.vertices: ")
    assert all(w in str(err.value) for w in words)


def _cruise_deviation(*sets: str) -> np.ndarray:
    """e(k) (6.15) of every agent's new plan against its own plan of the step before, shifted
    once (6.14): 10 s of cruise on the first lane of experiment B (steps 50-150, after the
    start), every agent broadcasting at every step."""
    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expB_n5.toml", ['comm.protocol="time"', *sets])
    result = dataclasses.replace(build_mission(sc), steps=150).run()
    speed = np.linalg.norm(result.velocities[50:, 0, :2], axis=-1)
    assert np.all(np.abs(speed - 0.7) < 1e-3)  # the leader cruises at the path's 0.7 m/s
    return result.deviation[50:]


def test_a_cruising_plan_shifted_once_is_still_the_plan_with_feedforward():
    """With velocity references along the horizon (`formation.feedforward`) and the shift
    padded by dead reckoning, a cruising plan does not brake at its end: shifted one step it
    is the next plan, far below eps = 0.05. The printed reading (zero velocity reference,
    (6.9)) brakes, and its plans are off by 0.035-0.05 after a single shift."""
    chosen = _cruise_deviation("formation.feedforward=true", 'comm.padding="extrapolate"')
    printed = _cruise_deviation("formation.feedforward=false", 'comm.padding="hold"')
    assert chosen.max() < 0.05 / 100
    assert np.median(printed[:, 0]) > 0.03 and np.median(printed[:, 1:]) > 0.045


def test_feedforward_moves_a_followers_reference_with_the_leader():
    """A follower's velocity reference is the leader's broadcast velocity (plus its offset's
    rate): on the straight lane, 0.7 m/s along x at every stage, and with dead-reckoned
    padding its position reference moves at that speed; without it, zero."""
    sets = ["formation.feedforward=true", 'comm.padding="extrapolate"']
    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expB_n5.toml", sets)
    mission = build_mission(sc)
    dataclasses.replace(mission, steps=60).run()
    follower = mission.agents[1]
    pos, vel = follower._reference(6.0, 60, np.zeros(3))
    np.testing.assert_allclose(vel[:, 0], 0.7, atol=1e-3)
    np.testing.assert_allclose(vel[:, 1:], 0.0, atol=1e-3)
    np.testing.assert_allclose(np.diff(pos[1:, 0]) / sc.simulation.ts_s, 0.7, atol=1e-3)
    follower.feedforward = False
    assert not follower._reference(6.0, 60, np.zeros(3))[1].any()


def _start_min_distance(name: str, *sets: str, steps: int = 100) -> float:
    """The smallest pairwise distance over the first `steps` control steps (the start, where
    the jittered drones settle into the formation), m."""
    sc = load_scenario(EXPERIMENTS_DIR / f"{name}.toml", list(sets))
    result = dataclasses.replace(build_mission(sc), steps=steps).run()
    return float(min_distance_over_time(result).min())


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    name=st.sampled_from(["ch6_expA_n5", "ch6_expB_n5", "ch6_expC_n5"]),
    seed=st.integers(0, 10_000),
    n=st.sampled_from([3, 5, 8]),
    eps=st.sampled_from([0.0, 0.05, 0.2]),
)
@example(name="ch6_expC_n5", seed=29, n=5, eps=0.0)  # the start that dipped 7.7 um inside
def test_planned_against_the_reachable_set_no_pair_comes_inside_d_safe(name, seed, n, eps):
    """Zero tolerance: with stage 1 planned against each neighbour's reachable set, no pair
    is ever closer than d_safe = 2 m, at eps = 0 (d_min = d_safe, no inflation) included."""
    sets = (f"seed={seed}", f"swarm.n_agents={n}", f"comm.epsilon={eps}", "nmpc.reachable_set=true")
    assert _start_min_distance(name, *sets) >= 2.0


def test_against_the_assumed_plans_alone_two_new_plans_close_in_past_d_safe():
    """The finding the reachable set answers (docs/thesis-notes.md, ch. 6): planned against
    the neighbours' shifted plans only, C's seed 29 at eps = 0 goes 7.7 um inside d_safe (with
    the readings before the reachable set: starts d_safe apart, no feed-forward, held plans)."""
    before = ("nmpc.reachable_set=false", "swarm.start_margin_m=0", "formation.feedforward=false",
              'comm.padding="hold"')  # fmt: skip
    d = _start_min_distance("ch6_expC_n5", "seed=29", "comm.epsilon=0", *before, steps=15)
    assert 2.0 - 1e-5 < d < 2.0


@settings(max_examples=25, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 10**6),
    n=st.sampled_from([3, 5, 8]),
    margin=st.sampled_from([0.0, 0.1, 0.3]),
)
def test_every_pair_starts_the_margin_beyond_d_safe(seed, n, margin):
    sets = [f"seed={seed}", f"swarm.n_agents={n}", f"swarm.start_margin_m={margin}"]
    sc = load_scenario(EXPERIMENTS_DIR / "ch6_expA_n5.toml", sets)
    x0 = initial_states(sc, leader_reference(sc))
    i, j = np.triu_indices(n, 1)
    assert np.linalg.norm(x0[i, :3] - x0[j, :3], axis=1).min() >= sc.nmpc.d_safe_m + margin
