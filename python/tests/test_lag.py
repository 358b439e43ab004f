"""The actuator lag from Python (issue 18): the task key actuator.time_constant round-trips and names itself
when bad, the summary reports the design's relative degrees, and the neuromuscular switching study's code
(a two-task smoke run; the committed study is examples/results/neuromuscular_switching.*)."""
import math

import numpy as np
import pytest

import finger_lq as fl
from finger_lq import studies


def test_the_time_constant_round_trips_and_a_bad_one_names_the_key():
    c = fl.TaskConfig.paper()
    assert c.actuator_time_constant == 0
    c.actuator_time_constant = 0.04
    text = c.to_yaml()
    assert "  time_constant: 0.04\n" in text
    assert fl.load_task_yaml(text).actuator_time_constant == 0.04
    for bad, message in ((-0.01, "actuator.time_constant must be finite and >= 0"),
                         (math.nan, "actuator.time_constant must be finite and >= 0"),
                         (0.0005, r"actuator.time_constant must be 0 \(no lag\) or > timing.dt / 2")):
        c.actuator_time_constant = bad
        with pytest.raises(fl.InvalidArgument, match=message) as e:
            fl.run_task(c)
        assert e.value.field == "actuator.time_constant"


def test_the_neuromuscular_study_rows_summary_and_figure(tmp_path):
    table = studies.neuromuscular_study(time_constants_ms=(0, 40), delays_ms=(0,), leads_ms=(150,),
                                        out=tmp_path / "n.csv", workers=2, progress=False)
    assert list(table["case"]) == [0, 1]
    assert list(table["time_constant_ms"]) == [0, 40]
    # The T = 0 row is the switching-time sweep's row of the paper's task at the same lead.
    plain = studies.switching_row(fl.TaskConfig.paper(), 150.0)
    for k in studies.SWEEP_COLUMNS:
        assert table[k][0] == pytest.approx(plain[k], nan_ok=True, rel=0, abs=0), k
    assert table["force_overshoot_N"][0] == plain["peak_lambda_N"] - 0.1
    r = fl.run_task(fl.TaskConfig.paper())
    assert r.summary["contact_design"]["relative_degree_sigma"] == [2]
    assert r.summary["contact_design"]["relative_degree_r"] == [2]
    rows = studies.summarise_neuromuscular(table)
    assert [(x["time_constant_ms"], x["delay_ms"], x["leads"]) for x in rows] == [(0, 0, 1), (40, 0, 1)]
    assert all(x["lead_min_impulse_ms"] == 150 for x in rows)
    path = studies.write_neuromuscular_summary(rows, tmp_path / "s.csv")
    assert path.read_text().splitlines()[0] == ",".join(studies.NEUROMUSCULAR_SUMMARY_COLUMNS)
    fig = studies.plot_neuromuscular(table)
    assert len(fig.axes) == 2 and len(fig.axes[0].lines) >= 2
    assert np.all(np.isfinite(table["impact_impulse_Ns"]))
