"""The tables the CLI prints: round-off shown as 0 against its key's scale, and a sweep table
that keeps every number and unit whole in an 80-column terminal."""

from __future__ import annotations

import io
import re
from types import SimpleNamespace

import pytest
from rich.cells import cell_len
from rich.console import Console

from mascot.apps.cli import ROUND_OFF, shown, summary_table, sweep_table, unit_of, unit_scales
from mascot.run.aggregate import PointStats, Stat


def _render(table, width: int) -> list[str]:
    console = Console(width=width, record=True, color_system=None, file=io.StringIO())
    console.print(table)
    return console.export_text().splitlines()


def _rows(lines: list[str]) -> dict[str, list[str]]:
    cells = (([c.strip() for c in line.strip("│ ").split("│")]) for line in lines)
    return {c[0]: c[1:] for c in cells if len(c) >= 3 and c[0]}


def test_round_off_against_the_scale_of_its_unit_is_zero():
    """A charge balance of 8.6e-14 Ah beside charges of tens of Ah is round-off; a micrometre
    beside metres is not (it is 1e-6 of the scale, far above ROUND_OFF)."""
    metrics = {
        "charge_ah": [40.0, 12.5],
        "charge_balance_error_ah": 8.6e-14,
        "max_residual_a": -2.0e-16,
        "gap_m": 1.0e-6,
        "d_min_m": 2.01,
    }
    rows = _rows(_render(summary_table(metrics), 120))
    assert rows["charge_balance_error_ah"] == ["0", "Ah"]
    assert rows["max_residual_a"] == ["0", "A"]
    assert rows["gap_m"] == ["1.000e-06", "m"]
    assert rows["d_min_m"] == ["2.010", "m"]
    assert unit_scales(list(metrics.items()))["Ah"] == 40.0
    # at the threshold, and a lone value against the unit itself
    assert shown(0.9 * ROUND_OFF * 40.0, 40.0) == "0"
    assert shown(1.1 * ROUND_OFF * 40.0, 40.0) != "0"
    assert shown(3e-12) == "0" and shown(-3e-12) == "0" and shown(0.0) == "0"


@pytest.mark.parametrize("lost", [False, True], ids=["all-finished", "runs-lost"])
def test_the_sweep_table_keeps_numbers_and_units_whole_at_80_columns(lost):
    """Three varied keys (one with a 15-character value), the longest metric name a swarm
    writes, numbers of every size: at 80 columns every row still shows its unit, the varied
    values, mean, std (and the runs it is over, when a point lost some) whole."""
    keys = ["comm.epsilon", "swarm.n_agents", "comm.protocol"]
    metrics = {
        "altitude_rmse_after_transient_m.transient_s": 123456.789,
        "bytes_sent.total": 98765432.1,
        "formation_rmse_m": 0.1234567,
        "charge_balance_error_ah": 8.6e-14,
        "communication_rate": 0.333333,
    }
    finished = 49 if lost else 50
    rows = [
        PointStats(
            {"comm.epsilon": eps, "swarm.n_agents": n, "comm.protocol": protocol},
            [f"r{k}" for k in range(50)],
            [],
            {m: Stat(v * (1 + eps), v / 7, finished) for m, v in metrics.items()},
        )
        for eps in (0.0, 0.05)
        for n in (5, 64)
        for protocol in ("event_triggered", "periodic")
    ]
    sweep = SimpleNamespace(keys=keys, seeds=list(range(50)), spec=SimpleNamespace(name="s"))
    lines = _render(sweep_table(sweep, SimpleNamespace(rows=rows)), 80)
    assert max(cell_len(line) for line in lines) <= 80
    assert "…" not in "".join(lines)  # nothing cut
    cells = [re.split(r"\s{2,}", line.strip()) for line in lines]
    scales = unit_scales([(m, row.stats[m].mean) for m in metrics for row in rows])
    for name in metrics:  # its table: from its title to the next one's
        start = [line.strip() for line in lines].index(name)
        table = cells[start : start + 6 + len(rows)]
        header = [c for line in table[1:5] for c in line]
        assert ("n" in header) == lost and "unit" in header
        for row in rows:
            stat, unit = row.stats[name], unit_of(name)
            whole = [*(shown(row.values[k]) for k in keys), shown(stat.mean, scales[unit]),
                     shown(stat.std, scales[unit]), *(["49/50"] if lost else []), unit]  # fmt: skip
            assert [c for c in whole if c] in table, (name, whole)
    assert scales["Ah"] == 1.0 and shown(8.6e-14 * 1.05, scales["Ah"]) == "0"
