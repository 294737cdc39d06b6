"""Clearance campaigns: the design, the Parquet store (resumable), the summary and freeplay's homogeneity."""

import json
import math

import numpy as np
import pytest

from aeroelastic.transient.campaign import axis, campaign_tasks, design, history_tasks, run_campaign, summarize
from aeroelastic.cli import main
from aeroelastic.errors import ParameterError
from aeroelastic.transient.sweep import task_key
from conftest import EPS

DEG = math.pi / 180.0


def test_freeplay_alone_is_homogeneous_the_limit_cycle_amplitude_over_the_gap_is_one_for_every_gap():
    # the dead band's force k (x - delta sign x) outside the band is homogeneous of degree one in (x, delta),
    # and the rest of Conner's section is linear: a start scaled with the gap gives the same history scaled,
    # so A / delta agrees to round-off (1e-9: the verdict reads splines through samples scaled alike; the
    # crossing tolerances 1e-12 (1 + |g0|) are the only terms not scaled); from one fixed start the runs
    # settle onto the same attracting cycle, whose A / delta then agrees to the verdict's tol of 1e-3
    gaps = [1.06 * DEG, 2.12 * DEG, 4.24 * DEG]
    tasks = campaign_tasks("conner-3dof-freeplay", speeds=[18.0], initial={"beta": [10.0 * DEG]},
                           gaps={"beta": gaps})
    scaled = [{**t, "initial.section.structure.beta": 3.0 * t["gap.beta"]} for t in tasks]
    for group, tol in ((scaled, 1e-9), (tasks, 1e-3)):
        rows = [{**{k: v for k, v in t.items() if k in ("speed", "gap.beta", "initial.section.structure.beta")},
                 "key": task_key(t), "status": "ok", **r} for t, r in zip(group, history_tasks(group))]
        assert [r["outcome"] for r in rows] == ["limit_cycle"] * 3
        summary = summarize(rows, gap_coordinates=tasks[0]["gap_coordinates"])
        points = summary["lco_amplitude_over_gap"][0]["points"]
        ratios = [p["amplitude_over_gap"] for p in points]
        assert [p["gap"] for p in points] == gaps and ratios[0] > 1.0
        np.testing.assert_allclose(ratios, ratios[0], rtol=tol)


def test_a_campaign_store_is_resumable_and_keyed_like_the_sweep_store(tmp_path):
    store = tmp_path / "c.parquet"
    options = dict(speeds=[100.0, 175.0], initial={"alpha": [0.1 * DEG, 1.0 * DEG]},
                   gaps={"alpha": [0.2 * DEG, 0.4 * DEG]}, t_end=100.0, engine="serial", progress=False,
                   limits={"alpha": "10deg"})
    summary, rows = run_campaign("fung-bridge-freeplay", store=store, **options)
    assert summary["histories"] == summary["computed"] == 8 and summary["failed"] == 0
    tasks = campaign_tasks("fung-bridge-freeplay", **{k: options[k] for k in ("speeds", "initial", "gaps",
                                                                                "t_end", "limits")})
    assert sorted(r["key"] for r in rows) == sorted(task_key(t) for t in tasks)
    import pyarrow.parquet as pq

    table = pq.read_table(store)
    assert table.num_rows == 8 and {"key", "speed", "gap.alpha", "outcome", "evidence", "n_events",
                                    "peak.section.structure.alpha"} <= set(table.column_names)
    # each row carries its summary's Evidence (verdicts.decide with the bounded-force theorem), as the same
    # history run alone as a summary carries it: level and statement, and its figures as JSON
    row = next(r for r in pq.read_table(store).to_pylist() if r["speed"] == 100.0 and r["gap.alpha"] == 0.2 * DEG
               and r["initial.section.structure.alpha"] == 1.0 * DEG)
    from aeroelastic.casefiles.loader import load_case

    alone = load_case("fung-bridge-freeplay").compile().at(speed=100.0).simulate(
        100.0, {"alpha": 1.0 * DEG}, record="summary", limits={"alpha": "10deg"}).verdict.evidence
    assert (row["evidence.level"], row["evidence.statement"]) == (alone.level, alone.statement)
    assert json.loads(row["evidence.figures"]).keys() == alone.to_dict()["figures"].keys()
    assert "outer_growth_rate" in alone.figures
    # a rerun computes nothing; one with a further speed computes only its four
    again, rows2 = run_campaign("fung-bridge-freeplay", store=store, **options)
    assert again["computed"] == 0 and rows2 == rows
    more, _ = run_campaign("fung-bridge-freeplay", store=store, **{**options, "speeds": [100.0, 175.0, 150.0]})
    assert more["computed"] == 4 and pq.read_table(store).num_rows == 12
    # exceedance: the 175 ft/s history from 1 deg in the 0.2 deg gap passes the 10 deg bound (Fig. 2's growth)
    by = {(r["gap.alpha"], r["initial.section.structure.alpha"]): r for r in summary["by_gap_and_start"]}
    assert by[(0.2 * DEG, 1.0 * DEG)]["exceedance_speed"] == 175.0


def test_the_store_keeps_every_column_of_rows_that_differ_and_survives_a_part_cut_short(tmp_path):
    from aeroelastic.transient.campaign import ParquetStore

    store = ParquetStore(tmp_path / "s.parquet")
    store.write({"key": "a", "status": "error", "error": "ModelError: x"})  # a failed history: no outcome columns
    store.write({"key": "b", "status": "ok", "outcome": "decayed", "peak.x": 0.5})
    store.flush()
    (store.parts / "part-000009.parquet").write_bytes(b"PAR1 cut short")  # a kill while a part was written
    store._lock.close()  # as the process ending would
    again = ParquetStore(tmp_path / "s.parquet")
    assert sorted(again.done) == ["b"]
    assert {r["key"]: r for r in again.rows}["b"]["peak.x"] == 0.5
    again.close()
    assert not again.parts.exists() and len(again.rows) == 2


def test_the_command_prints_its_summary_as_json(capsys, tmp_path):
    code = main(["campaign", "fung-bridge-freeplay", "--speeds", "100:175:2", "--initial", "alpha=0.1deg",
                 "--gap", "alpha=0.2deg:0.4deg:2", "--t-end", "100", "--engine", "serial", "--json",
                 "--store", str(tmp_path / "c.parquet"), "--plot", str(tmp_path / "c.png")])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["histories"] == 4 and set(out) >= {"by_gap_and_start", "lco_amplitude_over_gap"}
    assert (tmp_path / "c.png").stat().st_size > 1000


def test_axes_and_designs():
    # the ends converted to radians (one product by pi/180 each, as np.radians makes), then linspace's
    # lo + i (hi - lo) / 3: the difference (its ends' half-ulps amplified by (|hi| + |lo|) / |hi - lo| = 5/3,
    # and its own), the quotient, the product by i and the sum, against np.radians' one product: at most
    # 5.4 half-ulps (at 1.5 deg), 2.7 eps; a wrong conversion or spacing is off by percents
    assert axis("0.5deg:2deg:4", quantity="rotation") == pytest.approx(np.radians([0.5, 1.0, 1.5, 2.0]).tolist(),
                                                                       rel=2.7 * EPS, abs=0)
    assert axis("1,2.5") == [1.0, 2.5]
    assert axis("1:2") == [1.0, 2.0]   # LO:HI, the two ends, as every command's --speeds takes it
    with pytest.raises(ParameterError, match="a:b:n"):
        axis("1:2:3:4")
    grid = design({"a": [1, 2], "b": [3, 4, 5]})
    assert len(grid) == 6 and {"a": 2, "b": 5} in grid
    random = design({"a": [1, 2], "b": [3, 5]}, samples=50, seed=1)
    assert len(random) == 50 and all(1 <= p["a"] <= 2 and 3 <= p["b"] <= 5 for p in random)
    assert random == design({"a": [1, 2], "b": [3, 5]}, samples=50, seed=1)
