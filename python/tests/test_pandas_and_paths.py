"""TaskResult.to_pandas (pandas optional) and pathlib.Path wherever a path string is taken."""
import sys

import numpy as np
import pytest

import finger_lq as fl
from finger_lq import plot, studies


@pytest.fixture(scope="module")
def result():
    return fl.run_task(fl.TaskConfig.paper())


def test_to_pandas_holds_the_series(result):
    pd = pytest.importorskip("pandas")
    frame = result.to_pandas()
    assert isinstance(frame, pd.DataFrame)
    assert list(frame.columns) == list(result.columns) and frame.shape == result.series.shape
    # Exact: the frame's columns are copies of the series' doubles (the codes are small whole numbers).
    np.testing.assert_array_equal(frame.to_numpy(dtype=float), result.series)
    assert frame["phase"].dtype == np.int64 and frame["controller"].dtype == np.int64
    assert frame["pulling"].dtype == bool and frame["t_s"].dtype == np.float64


def test_to_pandas_is_a_copy(result):
    pytest.importorskip("pandas")
    frame = result.to_pandas()
    frame.loc[0, "t_s"] = 99.0
    assert result.series[0, 0] != 99.0


def test_to_pandas_without_pandas_says_how_to_install(result, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    with pytest.raises(ImportError, match=r"pip install 'finger_lq\[pandas\]'"):
        result.to_pandas()


def test_paths_are_accepted_as_pathlib_paths(result, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    written = result.write(out)
    assert sorted(p.split("/")[-1] for p in written) == sorted(
        ["series.csv", "ilqr_trace.csv", "summary.json", "task.yaml", "timings.json"])
    config = fl.load_task(out / "task.yaml")
    assert config.to_yaml() == result.config.to_yaml()
    saved = plot.load_result(out)
    assert len(saved.column("t_s")) == result.series.shape[0]
    sweep = tmp_path / "sweep.csv"
    sweep.write_text("lead_ms,success\n10.0,1\n")
    assert studies.read_sweep(sweep, columns=["lead_ms", "success"])["lead_ms"].tolist() == [10.0]
