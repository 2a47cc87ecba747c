"""The master's RunTable: what `twolink simulate` and the sweep runners read, write and summarize instead of a
DataFrame. It must give the same file, the same metrics and the same frame."""
import numpy as np
import pandas as pd
import pytest

from controller_fmu.core import ControllerSettings
from orchestrator.cosim.outputs import write_results
from orchestrator.cosim.table import RunTable
from orchestrator.studies.metrics import summary
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop_table

AWKWARD = [0.1, 1 / 3, -0.0, 5e-324, 1.7976931348623157e308, np.nan, np.inf, -np.inf, 1e16, -2.5e-310]


def awkward_table() -> RunTable:
    values = np.resize(np.array(AWKWARD), (10, 3))
    return RunTable(np.column_stack([np.arange(10) * 0.01, values]), ["time", "plant.q[1]", "a", "b"])


def test_a_column_is_a_view_of_the_table():
    table = awkward_table()
    table["a"][:] = 7.0
    assert (table.array[:, 2] == 7.0).all() and len(table) == 10


@pytest.mark.parametrize("shape, columns", [((3, 2), ["time"]), ((3,), ["time"])])
def test_a_table_of_another_shape_is_refused(shape, columns):
    with pytest.raises(ValueError, match="a table of shape"):
        RunTable(np.zeros(shape), columns)


def test_an_unknown_column_is_a_key_error():
    with pytest.raises(KeyError):
        awkward_table()["plant.q[9]"]


def test_a_table_and_its_frame_write_the_same_csv_bytes(tmp_path):
    table = awkward_table()
    write_results(table, tmp_path / "table.csv")
    write_results(table.to_frame(), tmp_path / "frame.csv")
    assert (tmp_path / "table.csv").read_bytes() == (tmp_path / "frame.csv").read_bytes()


def test_a_table_s_parquet_reads_back_as_its_frame(tmp_path):
    table = awkward_table()
    write_results(table, tmp_path / "r.parquet")
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "r.parquet"), table.to_frame(), check_exact=True)


def test_a_frame_s_integer_and_text_columns_keep_their_type(tmp_path):
    frame = pd.DataFrame({"time": [0.0, 0.5], "status": np.array([0, 3], dtype=np.int32), "label": ["a", "b,c"]})
    write_results(frame, tmp_path / "r.csv")
    assert (tmp_path / "r.csv").read_text().splitlines() == ['"time","status","label"', '0,0,"a"', '0.5,3,"b,c"']


def test_a_run_s_table_gives_its_frame_s_metrics(fmu_dir):
    system = closed_loop_system(fmu_dir, reference="square", controller={"technique": "tech1"})
    table = run_closed_loop_table(system, 1.0)
    limits = ControllerSettings().tau_min, ControllerSettings().tau_max
    assert np.abs(table["controller.tau[1]"]).max() == limits[1][0]  # a loop that reaches the limits
    assert summary(table, *limits) == summary(table.to_frame(), *limits)
