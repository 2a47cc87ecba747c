"""The rows a run records, as the master holds them: one float64 array, a column per name; pandas only on request.

`twolink simulate` and the sweep runners read, write and summarize this table without importing pandas
(about half a second of start-up per process, README "Speed"); the Python API frames it (`to_frame`).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Union

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

    Table = Union[pd.DataFrame, "RunTable"]  # what the metrics and the result writer read


class RunTable:
    """The rows of a run, a column per name; `table[name]` is the column as a numpy view (writable: it is the
    table's memory), `len(table)` the rows. What the metrics (orchestrator.studies.metrics) and the result writer
    (orchestrator.cosim.outputs) read of a pandas DataFrame, so that either serves them.

    Parameters
    ----------
    array : numpy.ndarray
        rows x columns, float64.
    columns : list of str
        Its column names, "time" first.
    """

    def __init__(self, array: np.ndarray, columns: list[str]):
        if array.ndim != 2 or array.shape[1] != len(columns):
            raise ValueError(f"a table of shape {array.shape} for {len(columns)} columns")
        self.array, self.columns = array, list(columns)
        self._index = {name: i for i, name in enumerate(self.columns)}

    def __len__(self) -> int:
        return self.array.shape[0]

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._index:
            raise KeyError(name)
        return self.array[:, self._index[name]]

    def to_frame(self) -> pd.DataFrame:
        import pandas as pd

        return pd.DataFrame(self.array, columns=self.columns)
