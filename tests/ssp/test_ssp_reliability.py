"""`twolink run-ssp` on hostile archives: one line, exit 2, before any FMU is loaded wherever it can be, and no
extraction folder left in TMPDIR however the run ends (docs/reliability.md, "SSP archives")."""
import io
import json
import os
import zipfile

import pytest
from helpers import twolink

from orchestrator.ssp.writer import SSD_NAME, write_ssp
from orchestrator.studies.scenario import closed_loop_system
from twolink_shared.slave import CONFIGURATION_FILE

COPY = "resources/controller_FLMPCController.fmu"  # the controller's configured copy


@pytest.fixture
def temp_dir(tmp_path):
    """A TMPDIR of the test's own: whatever is left in it afterwards leaked."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    return folder


def loop_archive(fmu_dir, path):
    return write_ssp(closed_loop_system(fmu_dir, master="jacobi"), path, stop_time=0.1)


def rewritten(good, path, ssd=lambda text: text, entry=None, extra=()):
    """A copy of the archive `good` with its SSD's text edited, one entry (name, edit) edited, entries added."""
    with zipfile.ZipFile(good) as source, zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as target:
        for info in source.infolist():
            data = source.read(info)
            if info.filename == SSD_NAME:
                data = ssd(data.decode()).encode()
            if entry and info.filename == entry[0]:
                data = entry[1](data)
            target.writestr(info.filename, data)
        for name, data in extra:
            target.writestr(name, data)
    return path


def configuration(edit):
    """An edit of an FMU (bytes) that replaces its configuration file by edit(the configuration as a dict)."""
    def edited(fmu: bytes) -> bytes:
        buffer = io.BytesIO()
        with zipfile.ZipFile(io.BytesIO(fmu)) as source, zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as target:
            for info in source.infolist():
                data = source.read(info)
                if info.filename == f"resources/{CONFIGURATION_FILE}":
                    data = edit(json.loads(data))
                target.writestr(info.filename, data)
        return buffer.getvalue()
    return edited


def run_ssp(path, *options, temp_dir):
    return twolink("run-ssp", str(path), *options, env={**os.environ, "TMPDIR": str(temp_dir)}, timeout=120)


def assert_refused(result, message, temp_dir, out):
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert len(result.stderr) < 500, result.stderr
    assert message in result.stderr, result.stderr
    assert not out.exists() and list(temp_dir.iterdir()) == []


HOSTILE = {  # name: (archive edit as rewritten's keywords, extra options, the message)
    "stopTime 1e300": (dict(ssd=lambda t: t.replace('stopTime="0.1"', 'stopTime="1e300"')), [],
                       "stop time 1e+300 s: the result would hold 1e+302 rows"),
    "baseStepSize 1e-300": (dict(ssd=lambda t: t.replace('baseStepSize="0.01"', 'baseStepSize="1e-300"')), [],
                            "step 1e-300 s (the archive's baseStepSize): must be >= 1e-09 s"),
    "baseStepSize 0": (dict(ssd=lambda t: t.replace('baseStepSize="0.01"', 'baseStepSize="0"')), [],
                       "step 0.0 (the archive's baseStepSize): must be a finite number > 0"),
    "--stop-time 1e300": ({}, ["--stop-time", "1e300"], "stop time 1e+300 s: the result would hold"),
    "--step 1e-300": ({}, ["--step", "1e-300"], "step 1e-300 s (--step): must be >= 1e-09 s"),
    "300 MB of zeros": (dict(extra=[("resources/zeros.bin", bytes(300_000_000))]), [],
                        "its entries unpack to 288 MiB, more than 256 MiB"),
    "an absolute entry": (dict(extra=[("/etc/x.txt", b"x")]), [], "entry '/etc/x.txt': must be a relative path"),
    "a backslashed entry": (dict(extra=[("resources\\x.txt", b"x")]), [], "entry 'resources\\\\x.txt': must be"),
    "a missing FMU": (dict(ssd=lambda t: t.replace(COPY, "resources/missing.fmu")), [],
                      "component 'controller': its FMU 'resources/missing.fmu' is not in the archive"),
    "a configuration over 64 kB": (dict(entry=(COPY, configuration(lambda c: json.dumps({**c, "pad": "x" * 70_000})
                                                                   .encode()))), [],
                                   f"{CONFIGURATION_FILE}: unreadable (larger than 65536 bytes)"),
    "a configuration nested 30,000 deep": (dict(entry=(COPY, configuration(
        lambda c: b'{"parameters": ' + b"[" * 30_000 + b"]" * 30_000 + b"}"))), [],
        f"{CONFIGURATION_FILE}: unreadable (nested too deeply)"),
    "a configuration with a huge array": (dict(entry=(COPY, configuration(
        lambda c: json.dumps({**c, "parameters": {**c["parameters"], "lambda": [0] * 20_000}}).encode()))), [],
        "initialization failed: lambda = [0, 0, 0, 0, 0, 0, 0, 0, ...]: must be a number"),  # was: 40 kB of zeros
}


@pytest.mark.parametrize("case", HOSTILE)
def test_a_hostile_archive_is_one_line_and_leaves_nothing(fmu_dir, tmp_path, temp_dir, case):
    edit, options, message = HOSTILE[case]
    path = rewritten(loop_archive(fmu_dir, tmp_path / "good.ssp"), tmp_path / "hostile.ssp", **edit)
    out = tmp_path / "out.csv"
    result = run_ssp(path, *options, "--out", str(out), temp_dir=temp_dir)
    assert_refused(result, message, temp_dir, out)


def test_a_standalone_copy_configured_from_another_fmu_is_one_line(standalone_dir, tmp_path, temp_dir):
    wrong = configuration(lambda c: json.dumps({**c, "configured_from": "{00000000-0000-0000-0000-000000000000}"})
                          .encode())
    path = rewritten(loop_archive(standalone_dir, tmp_path / "good.ssp"), tmp_path / "hostile.ssp",
                     entry=(COPY, wrong))
    out = tmp_path / "out.csv"
    result = run_ssp(path, "--out", str(out), temp_dir=temp_dir)
    assert_refused(result, "component 'controller' (resources/controller_FLMPCController.fmu): controller: "
                           "fmi2Instantiate", temp_dir, out)  # was: a traceback, "Failed to instantiate model"


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_an_archive_that_is_no_file_is_named_and_never_opened(tmp_path, kind):
    path = tmp_path / "x.ssp"
    if kind == "fifo":
        os.mkfifo(path)
    else:
        path.symlink_to("/dev/zero")
    result = twolink("run-ssp", str(path), "--stop-time", "1", "--out", str(tmp_path / "out.csv"), timeout=60)
    assert result.returncode == 2 and ("is a FIFO" if kind == "fifo" else "is a character device") in result.stderr


def test_a_run_that_fails_mid_way_leaves_no_extraction_folder(fmu_dir, tmp_path, temp_dir):
    out = tmp_path / "out.csv"
    result = run_ssp(loop_archive(fmu_dir, tmp_path / "loop.ssp"), "--step", "0.004", "--stop-time", "0.04",
                     "--out", str(out), temp_dir=temp_dir)  # 4 ms does not divide the controller's Ts = 10 ms
    assert_refused(result, "component 'controller' at t = 0 s: controller: ", temp_dir, out)  # was: 3 folders left
