"""Result CSV writers side by side: pandas' to_csv (%.17g), numpy's savetxt (%.17g), a row written as it comes
(each float's shortest repr), and pyarrow's C++ writer (what `twolink simulate` uses: orchestrator/cosim/outputs.py).

A frame shaped like a 200 s closed loop (20,001 rows x 31 columns of floats of every magnitude); CPU
seconds of each, interleaved over rounds, medians; and whether each file reads back exactly.
Run: .venv/bin/python benchmarks/bench_result_files.py [--rows 20001] [--rounds 3]
"""
from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from orchestrator.bench.timing import CLOCK
from orchestrator.cosim.outputs import write_results


def frame(rows: int, columns: int = 31) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    values = rng.standard_normal((rows, columns)) * 10.0 ** rng.integers(-5, 5, (rows, columns))
    values[:, 0] = np.arange(rows) * 0.01
    return pd.DataFrame(values, columns=["time"] + [f"plant.x[{i}]" for i in range(1, columns)])


def pandas_csv(data: pd.DataFrame, path: Path):
    data.to_csv(path, index=False, float_format="%.17g")


def numpy_savetxt(data: pd.DataFrame, path: Path):
    np.savetxt(path, data.to_numpy(), fmt="%.17g", delimiter=",", header=",".join(data.columns), comments="")


def rows_as_they_come(data: pd.DataFrame, path: Path):
    with open(path, "w") as file:
        file.write(",".join(data.columns) + "\n")
        for row in data.to_numpy().tolist():  # what a master writing each step's row would do
            file.write(",".join(map(repr, row)) + "\n")


WRITERS = {"pandas to_csv %.17g": pandas_csv, "numpy savetxt %.17g": numpy_savetxt,
           "rows as they come (repr)": rows_as_they_come, "pyarrow (write_results)": write_results}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=20001)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    data = frame(args.rows)
    seconds, exact = {name: [] for name in WRITERS}, {}
    with tempfile.TemporaryDirectory() as scratch:
        for _ in range(args.rounds):
            for name, write in WRITERS.items():
                path = Path(scratch) / "r.csv"
                start = CLOCK()
                write(data, path)
                seconds[name].append(CLOCK() - start)
                back = np.loadtxt(path, delimiter=",", skiprows=1)  # numpy's parser rounds correctly
                exact[name] = np.array_equal(back, data.to_numpy())
        print(f"{args.rows} rows x {data.shape[1]} columns, CPU s (median of {args.rounds}):")
        for name, times in seconds.items():
            print(f"  {name:<26} {np.median(times):7.3f} s   reads back exactly: {exact[name]}")


if __name__ == "__main__":
    main()
