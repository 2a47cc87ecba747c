"""Result files: exact values, the cross-check header, and never destroying what is at the path.

A FIFO or a character device is written through and stays what it was; a symlink's target is written and
the link kept; a block device or a socket is refused in one line; a full disk or a file-size limit is one
line and leaves no file behind.
"""
import math
import os
import socket
import stat
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from orchestrator.cosim.outputs import atomic_output, checked_output, write_json, write_results
from orchestrator.errors import UserError

AWKWARD = [0.1, 1 / 3, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, math.nan, math.inf,
           -math.inf, 1e16, 1.2345678901234568e17, 0.30000000000000004, 1e-7, 100.0, -2.5e-310]


def frame(rows: int = 3) -> pd.DataFrame:
    values = np.resize(np.array(AWKWARD), (rows, 3))
    return pd.DataFrame({"time": np.arange(rows) * 0.01, "plant.q[1]": values[:, 0], "controller.tau[1]": values[:, 1],
                         "controller.status": values[:, 2]})


def same_floats(a, b) -> bool:
    """Equal bit for bit: NaN equals NaN, -0.0 is not 0.0."""
    return np.array_equal(np.asarray(a, dtype=float).view(np.int64), np.asarray(b, dtype=float).view(np.int64))


def test_csv_values_read_back_exactly_under_a_quoted_header(tmp_path):
    data = pd.DataFrame({"time": AWKWARD, "x[1]": AWKWARD[::-1]})
    write_results(data, tmp_path / "r.csv")
    lines = (tmp_path / "r.csv").read_text().splitlines()
    assert lines[0] == '"time","x[1]"'
    back = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert same_floats(back, data.to_numpy())


def test_parquet_values_are_exact(tmp_path):
    data = frame(20)
    write_results(data, tmp_path / "r.parquet")
    assert same_floats(pd.read_parquet(tmp_path / "r.parquet").to_numpy(), data.to_numpy())


def read_fifo(path: Path) -> tuple[threading.Thread, list]:
    """A thread that opens the FIFO at `path` for reading and collects everything written to it."""
    received = []
    reader = threading.Thread(target=lambda: received.append(Path(path).read_bytes()), daemon=True)
    reader.start()
    return reader, received


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_fifo_is_written_through_and_stays_a_fifo(tmp_path, suffix):
    fifo = tmp_path / f"pipe{suffix}"
    os.mkfifo(fifo)
    reader, received = read_fifo(fifo)
    write_results(frame(), fifo)
    reader.join(timeout=30)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    write_results(frame(), tmp_path / f"plain{suffix}")
    assert received == [(tmp_path / f"plain{suffix}").read_bytes()]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([fifo.name, f"plain{suffix}"])  # no temporary file


def test_json_into_a_fifo(tmp_path):
    fifo = tmp_path / "metrics.json"
    os.mkfifo(fifo)
    reader, received = read_fifo(fifo)
    write_json({"iae_q1": 0.5}, fifo)
    reader.join(timeout=30)
    assert received == [b'{\n  "iae_q1": 0.5\n}\n'] and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_a_character_device_is_written_through_and_stays_one(tmp_path):
    null = tmp_path / "null"  # a private /dev/null: the system's is never put at risk by a failing test
    try:
        os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, OSError) as error:
        pytest.skip(f"cannot make a device node here ({error})")
    write_results(frame(), null)
    write_json({"a": 1.0}, null)
    assert stat.S_ISCHR(os.stat(null).st_mode) and os.stat(null).st_rdev == os.makedev(1, 3)
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert list(tmp_path.iterdir()) == [null]


def test_a_symlink_is_kept_and_its_target_written(tmp_path):
    target = tmp_path / "data" / "run.csv"
    target.parent.mkdir()
    target.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    dangling = tmp_path / "dangling.csv"
    dangling.symlink_to(tmp_path / "data" / "new.csv")
    write_results(frame(), link)
    write_results(frame(), dangling)
    assert link.is_symlink() and os.readlink(link) == str(target)
    assert dangling.is_symlink() and (tmp_path / "data" / "new.csv").is_file()
    assert pd.read_csv(link).shape == (3, 4) and sorted(p.name for p in target.parent.iterdir()) == ["new.csv",
                                                                                                     "run.csv"]


def test_a_socket_is_refused_in_one_line(tmp_path):
    path = tmp_path / "s.csv"
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(path))
        with pytest.raises(UserError, match=r"s.csv: is a socket, not a file: not writing to it"):
            checked_output(path)
        assert stat.S_ISSOCK(os.stat(path).st_mode)


FILE_SIZE_LIMITED = """
import resource, signal, sys
import numpy as np, pandas as pd
from orchestrator.cosim.outputs import write_results
from orchestrator.errors import UserError
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # the write fails with EFBIG instead of killing the process
resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))
try:
    write_results(pd.DataFrame(np.random.default_rng(0).random((20000, 8))), sys.argv[1])
except UserError as error:
    print(error)
"""


def test_a_file_size_limit_is_one_line_and_leaves_no_file(tmp_path):
    out = tmp_path / "big.csv"
    result = subprocess.run([sys.executable, "-c", FILE_SIZE_LIMITED, str(out)], capture_output=True, text=True,
                            timeout=120)
    assert result.stdout == f"output file {out}: cannot write it (File too large)\n", result
    assert result.stderr == "" and list(tmp_path.iterdir()) == []


@pytest.fixture
def full_disk(tmp_path):
    """A 64 KiB tmpfs (root only; skipped elsewhere)."""
    folder = tmp_path / "small"
    folder.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(folder)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    yield folder
    subprocess.run(["umount", str(folder)], check=True)


def test_a_full_disk_is_one_line_and_leaves_no_file(full_disk):
    data = pd.DataFrame(np.random.default_rng(0).random((20000, 8)))
    for name in ("r.csv", "r.parquet"):
        with pytest.raises(UserError, match=f"output file {full_disk}/{name}: cannot write it "
                                            r"\(No space left on device\)"):
            write_results(data, full_disk / name)
    assert list(full_disk.iterdir()) == []


def test_an_error_inside_the_block_removes_the_temporary_file(tmp_path):
    with pytest.raises(ZeroDivisionError):
        with atomic_output(tmp_path / "x.csv") as tmp:
            tmp.write_text("half")
            1 / 0
    assert list(tmp_path.iterdir()) == []
