"""The master's record_every: fewer rows, the same run (only the connected outputs exchanged between rows)."""
import numpy as np
import pandas as pd
import pytest

from orchestrator.cosim.master import System
from orchestrator.errors import UserError
from orchestrator.studies.scenario import closed_loop_system, run_closed_loop


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_rows_every_n_steps_are_the_full_runs_rows(fmu_dir, master):
    system = closed_loop_system(fmu_dir, reference="square", master=master)
    full = run_closed_loop(system, 1.0)
    every = run_closed_loop(system, 1.0, record_every=7)  # 100 steps: rows 0, 7, ..., 98 and 100
    kept = list(range(0, 100, 7)) + [100]
    expected = full.iloc[kept].reset_index(drop=True).drop(columns="controller.step_time_us")
    pd.testing.assert_frame_equal(every.drop(columns="controller.step_time_us"), expected, check_exact=True)
    assert np.array_equal(every["time"], full["time"].to_numpy()[kept])


def test_record_every_must_be_a_whole_number(fmu_dir):
    with System(closed_loop_system(fmu_dir)) as running:
        for bad in (0, 1.5):
            with pytest.raises(UserError, match="whole number"):
                running.run(0.1, record_every=bad)
