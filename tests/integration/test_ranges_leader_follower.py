"""The ranges of the leader-follower NMPC sections (ch. 4, 5: `[nmpc]`, `[nmpc.weights.*]`,
`[recovery]`, `[metrics]`) and of the ch. 5 planner, and the coverage raster's budget: an
extreme value is one `error:` line naming the key, from `mascot validate` and `mascot run`
alike (exit 2, no traceback, no warning, nothing written), before any work."""

from __future__ import annotations

from pathlib import Path

import pytest

from mascot.scenarios.files import EXPERIMENTS_DIR
from mascot.scenarios.loading import load_as
from mascot.scenarios.schema import range_of
from mascot.systems.online_planner.schema import (
    MAX_RASTER_CELLS,
    OnlineCoverageScenario,
    check_raster,
)

CH4, CH5 = "ch4_sine_n5", "ch5_rect_n3"
HUGE_INT = str(10**30)
# A ch. 5 file with the rectangle shorthand (its defaults are the 100 x 60 m rectangle).
SHORTHAND = 'kind = "swarm"\nstrategy = "online_planner"\n'

# name -> (scenario, --set values, words the error line must hold)
CASES = {
    # the listed cases
    "gamma-overflow": (CH5, ("planner.gamma=1e308",), ("planner.gamma", "(0, 1000]")),
    "cell-tiny": (CH5, ("planner.cell_m=1e-6",), ("planner.cell_m", "[0.01, 5]")),
    "raster-over-budget": (
        CH5,
        ("planner.cell_m=0.01",),
        ("planner.cell_m", "1.92e+08 cells", "2.5 GB", "4e+07", "cell_m >= 0.022 m"),
    ),
    "area-17-pib": (
        CH5,
        ("area.vertices=[[0,0],[1e6,0],[1e6,1e6],[0,1e6]]",),
        ("area.vertices",),  # refused by the coordinates' range, else by the raster's budget
    ),
    "raster-huge-area": (
        CH5,
        ("area.vertices=[[0,0],[1e5,0],[1e5,1e5],[0,1e5]]",),
        ("area.vertices", "1.6e+11 cells", "planner.cell_m", "smaller area"),
    ),
    "raster-large-area": (
        CH5,
        ("area.vertices=[[0,0],[1e4,0],[1e4,1e4],[0,1e4]]",),
        ("planner.cell_m", "area.vertices", "1.62e+09 cells", "cell_m >= 1.6"),
    ),
    "raster-shorthand": (
        ("square.toml", SHORTHAND),
        ("area.width_m=20000", "area.height_m=20000"),
        (
            "planner.cell_m",
            "20000 x 20000 m area (area.width_m x area.height_m)",
            "6.44e+09 cells",
            "cell_m >= 3.18 m",
        ),
    ),
    "raster-shorthand-too-large": (
        ("square.toml", SHORTHAND),
        ("area.width_m=100000", "area.height_m=50000"),
        ("area.width_m:", "5 m"),
    ),
    "raster-baseline": (
        CH5,
        ("planner.kind=boustrophedon", "planner.cell_m=0.02"),
        ("planner.cell_m", "1.5e+07 cells", "baseline's raster", "cell_m >= 0.0246 m"),
    ),
    "raster-high-altitude": (
        CH5,
        ("altitude.z_max_m=500",),
        ("planner.cell_m", "grown by 1e+03 m", "altitude.z_max_m = 500 m", "cell_m >= 0.33 m"),
    ),
    "raster-wide-camera": (
        CH5,
        ("camera.aperture_deg=170", "altitude.z_max_m=1000", "planner.cell_m=0.05"),
        ("altitude.z_max_m:", "2.29e+04 m", "camera.aperture_deg"),
    ),
    # the NMPC: horizons that keep the QP real-time, weights, penalties
    "np-over": (CH4, ("nmpc.np=31",), ("nmpc.np", "[1, 30]")),
    "np-huge-int": (CH4, (f"nmpc.np={HUGE_INT}",), ("nmpc.np", "[1, 30]")),
    "nc-over": (CH5, ("nmpc.nc=11", "nmpc.np=20"), ("nmpc.nc", "[1, 10]")),
    "weight-overflow": (
        CH4,
        ("nmpc.weights.leader_tracking.w_p=1e308",),
        ("nmpc.weights.leader_tracking.w_p", "[0, 1000]"),
    ),
    "weight-ch5-negative": (
        CH5,
        ("nmpc.weights.follower_recovery.w_f=-1",),
        ("nmpc.weights.follower_recovery.w_f", "[0, 1000]"),
    ),
    "smooth-eps-tiny": (CH4, ("nmpc.smooth_eps_m=1e-308",), ("nmpc.smooth_eps_m", "[0.001, 1]")),
    "penalty-huge": (CH4, (f"nmpc.collision_penalty={HUGE_INT}",), ("nmpc.collision_penalty",)),
    "r-overlap-one": (CH4, ("nmpc.r_overlap=1",), ("nmpc.r_overlap", "(0, 0.95]")),
    "du-max-ch5-overflow": (CH5, ("nmpc.du_max_mps=1e308",), ("nmpc.du_max_mps", "[0.001, 10]")),
    "uz-max-zero": (CH4, ("nmpc.uz_max_mps=0",), ("nmpc.uz_max_mps",)),
    "lm-overflow": (CH5, ("nmpc.levenberg_marquardt=1e308",), ("nmpc.levenberg_marquardt",)),
    # recovery and metrics
    "stall-overflow": (CH5, ("recovery.stall_s=1e308",), ("recovery.stall_s", "(0, 3600]")),
    "exit-overlap-one": (CH4, ("recovery.exit_overlap=1",), ("recovery.exit_overlap",)),
    "transient-overflow": (CH4, ("metrics.transient_s=1e308",), ("metrics.transient_s",)),
    # the planner
    "dx-huge": (CH5, ("planner.dx_max_m=1e308",), ("planner.dx_max_m", "(0, 2]")),
    "rho-huge-int": (CH5, (f"planner.rho={HUGE_INT}",), ("planner.rho", "[0, 1000]")),
    "safedist-overflow": (CH5, ("planner.safedist_m=-1e308",), ("planner.safedist_m",)),
    "h-thr-zero": (CH5, ("planner.h_thr_pct=0",), ("planner.h_thr_pct",)),
}

PARAMS = [
    pytest.param(target, sets, words, command, id=f"{name}[{command}]")
    for name, (target, sets, words) in CASES.items()
    for command in ("validate", "run")
]


@pytest.mark.parametrize(("target", "sets", "words", "command"), PARAMS)
def test_out_of_range_is_one_line_exit_2_and_writes_nothing(
    refuses, tmp_path, target, sets, words, command
):
    if isinstance(target, tuple):
        name, content = target
        (tmp_path / name).write_text(content)
        target = name
    refuses(command, target, sets, words, tmp_path)


def _ch5(*sets: str) -> OnlineCoverageScenario:
    return load_as(OnlineCoverageScenario, EXPERIMENTS_DIR / f"{CH5}.toml", list(sets))


def test_the_raster_budget_counts_the_cells_the_planner_builds():
    """The check counts the cells `CoverageGrid` allocates (the planner's, with its margin):
    the smallest cell it names fits the budget, and a cell just below it does not."""
    import math

    from mascot.errors import ConfigError
    from mascot.metrics.coverage_grid import CoverageGrid
    from mascot.systems.online_planner.schema import raster_margin_m

    sc = _ch5()
    grid = CoverageGrid(sc.area.polygon, cell_m=sc.planner.cell_m, margin_m=raster_margin_m(sc))
    assert grid.shape == (120 * 4, 160 * 4)  # 100 x 60 m grown by 30 m each side

    def cells(cell_m: float) -> int:  # as CoverageGrid counts them
        return math.ceil(120 / cell_m - 1e-9) * math.ceil(160 / cell_m - 1e-9)

    assert cells(0.022) <= MAX_RASTER_CELLS < cells(0.0219)
    with pytest.raises(ConfigError, match=r"cell_m >= 0\.022 m"):
        _ch5("planner.cell_m=0.0219")
    check_raster(_ch5("planner.cell_m=0.022"))
    # The boustrophedon baseline builds no planner raster: its bounding box alone counts
    # (9.6e6 cells of 0.025 m; with the planner's margin they would be 3.1e7, above its cap).
    check_raster(_ch5("planner.cell_m=0.025", "planner.kind=boustrophedon"))
    with pytest.raises(ConfigError, match=r"baseline's raster may have at most 1e\+07 cells"):
        _ch5("planner.cell_m=0.024", "planner.kind=boustrophedon")


def test_the_ch5_sections_keep_the_shared_ranges():
    """A ch. 5 section that only changes defaults keeps the range of the section it
    specialises (the ch. 4 one, or the shared swarm one)."""
    from mascot.systems.path_nmpc.schema import SwarmPathScenario

    def fields(model, prefix=""):
        for name, field in model.model_fields.items():
            sub = field.annotation
            if isinstance(sub, type) and hasattr(sub, "model_fields"):
                yield from fields(sub, f"{prefix}{name}.")
            else:
                yield f"{prefix}{name}", field

    ch4 = dict(fields(SwarmPathScenario))
    ch5 = dict(fields(OnlineCoverageScenario))
    shared = sorted(set(ch4) & set(ch5))
    assert len(shared) > 40
    for key in shared:
        assert range_of(ch5[key]) == range_of(ch4[key]), key
    assert range_of(ch5["nmpc.du_max_mps"]) == (0.001, 10, False)
    assert range_of(ch5["planner.cell_m"]) == (0.01, 5, False)


@pytest.mark.parametrize(
    "sets",
    [
        ("nmpc.weights.leader_tracking.w_p=1e-308", "nmpc.weights.follower_tracking.w_l=0"),
        ("nmpc.levenberg_marquardt=100", "planner.gamma=1000", "planner.rho=1000"),
        ("nmpc.r_overlap=1e-308", "planner.safedist_m=-100", "metrics.transient_s=86400"),
    ],
    ids=["tiny-weights", "largest-damping-and-turns", "extremes"],
)
def test_accepted_extremes_run_without_warnings_or_nan(mascot_here, tmp_path, sets):
    args = [a for item in sets for a in ("--set", item)]
    proc = mascot_here(
        "run", CH5, "--out", "out", "--quiet", "--no-plots", "--set",
        "simulation.max_time_s=2", *args, cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "warning" not in proc.stderr.lower() and "Traceback" not in proc.stderr, proc.stderr
    text = (Path(tmp_path) / "out" / "metrics.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
