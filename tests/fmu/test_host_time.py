"""The closed loop in hosts that count time their own way: the project's C hosts (tests/fmu/c_host) run both FMUs
(controller, then plant: the master's Gauss-Seidel order; and Jacobi) with the time as t = k h, as t += h (after 382
steps of 0.01 s: 3.8199999999999625) and as k h moved by up to 3 ulps, and must give the master's numbers
(`twolink simulate`: orchestrator.cosim.master.System) for the standalone FMI 2.0 and 3.0 FMUs and the pythonfmu
FMUs. The controller samples at k Ts whatever the host's float (core.sample_instant); before, t += h put the
square's preview 18 Ts ahead on the other side of its edge at 4 s: 0.076 rad, 153 N.m off.

The tolerances: the loop's computations are the same, so only the order of floating-point operations may differ
(none does here: the C host and FMPy make the same calls); 1e-9 rad and 1e-6 N.m are round-off's 1e-16 relative
amplified by the loop's sensitivity over 1000 steps, far below any other trajectory (a torque saturating one
step early differs by up to 300 N.m).
"""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import missing_tool

from orchestrator.host_env import host_environment
from orchestrator.registry import CONTROLLER, PLANT
from orchestrator.studies.scenario import closed_loop_system

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
from host_agreement import Extracted, compile_host, host_run, loop_command, master_rows  # noqa: E402

STEP, STOP = 0.01, 10.0  # the square's edges at 2, 4, 6, 8 s
Q_TOL, TAU_TOL = 1e-9, 1e-6
EXIT_AFTER_THE_RESULTS = (0, -6, -11)  # pythonfmu's use after free at exit (test_c_host.py): every row is out


@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> dict:
    """fmi2_host and fmi3_host, compiled against FMPy's FMI headers."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler (cc or gcc) on PATH: the C hosts cannot be built")
    out = tmp_path_factory.mktemp("hosts")
    return {version: compile_host(compiler, version, out / f"fmi{version}_host") for version in (2, 3)}


def assert_same_loop(host: np.ndarray, master: np.ndarray):
    """Every row: the host's time within its own round-off of k h, q (and qd) within Q_TOL, tau within TAU_TOL."""
    assert host.shape == master.shape
    np.testing.assert_allclose(host[:, 0], master[:, 0], rtol=0, atol=1e-9)
    tau_error = np.abs(host[:, 1:3] - master[:, 1:3]).max(axis=1)
    q_error = np.abs(host[:, 3:] - master[:, 3:]).max(axis=1)
    worst = int(np.argmax(np.maximum(tau_error / TAU_TOL, q_error / Q_TOL)))
    assert tau_error.max() <= TAU_TOL and q_error.max() <= Q_TOL, (
        f"max |tau| error {tau_error.max():.3g} N.m, |q| error {q_error.max():.3g} rad; worst at "
        f"t = {master[worst, 0]:.2f} s")


def run_case(fmu_dir: Path, host: list[str], tmp_path: Path, reference: str, master: str, env: dict,
             step: float = STEP, pythonfmu: bool = False, time_modes=("sum", "product", "jitter")):
    """The host (its command's start: the binary, or wine and the binary) over the loop of `fmu_dir`'s FMUs, with
    each way of counting time, against the master."""
    system = closed_loop_system(fmu_dir, reference=reference, master=master, step=step)
    controller = Extracted(fmu_dir / CONTROLLER.fmu, tmp_path / "controller")
    plant = Extracted(fmu_dir / PLANT.fmu, tmp_path / "plant")
    expected = master_rows(system, STOP)
    assert np.abs(expected[:, 1]).max() == 200.0  # driven into the limits, not at rest
    for time_mode in time_modes:
        result, rows = host_run(loop_command(host, controller, plant, system, time_mode, STOP), env)
        assert len(rows) == len(expected), f"exit {result.returncode}, {len(rows)} rows: {result.stderr[-2000:]}"
        assert result.returncode in (EXIT_AFTER_THE_RESULTS if pythonfmu else (0,)), result.stderr[-2000:]
        assert_same_loop(rows, expected)


CASES = [(reference, master) for reference in ("square", "sine", "step") for master in ("gauss-seidel", "jacobi")]


@pytest.mark.parametrize("reference, master", CASES)
@pytest.mark.parametrize("version", [2, 3])
def test_a_standalone_loop_in_a_host_counting_its_own_time_equals_the_master(
        standalone_dir, standalone3_dir, hosts, tmp_path, version, reference, master):
    fmu_dir = standalone_dir if version == 2 else standalone3_dir
    run_case(fmu_dir, [str(hosts[version])], tmp_path, reference, master, env={})


@pytest.mark.parametrize("reference, master", [case for case in CASES if case[1] == "gauss-seidel"]
                         + [("square", "jacobi")])
def test_the_pythonfmu_loop_in_a_host_counting_its_own_time_equals_the_master(fmu_dir, hosts, tmp_path,
                                                                              reference, master):
    run_case(fmu_dir, [str(hosts[2])], tmp_path, reference, master, env=host_environment(), pythonfmu=True)


@pytest.mark.parametrize("version", [2, 3])
def test_a_step_of_half_the_sampling_time_holds_between_samples_whatever_the_time(
        standalone_dir, standalone3_dir, hosts, tmp_path, version):
    """h = Ts / 2: every other communication point is a sample instant, the others hold the torque; t += h
    drifts off both kinds of point."""
    fmu_dir = standalone_dir if version == 2 else standalone3_dir
    run_case(fmu_dir, [str(hosts[version])], tmp_path, "square", "gauss-seidel", env={}, step=STEP / 2)


@pytest.mark.tools
def test_the_win64_loop_under_wine_counting_its_own_time_equals_the_master(standalone_dir, tmp_path):
    """The win64 binaries (mingw-w64) in the FMI 2.0 host cross-compiled alike, under wine: another C library's
    sin and cos, the same numbers to round-off (measured: 1.3e-15 rad, 2.1e-12 N.m on the square)."""
    mingw, wine = shutil.which("x86_64-w64-mingw32-gcc"), shutil.which("wine64") or shutil.which("wine")
    if mingw is None or wine is None:
        missing_tool("mingw-w64 or wine is not installed (Debian: gcc-mingw-w64-x86-64, wine64)")
    host = compile_host(mingw, 2, tmp_path / "fmi2_host.exe")
    env = {"WINEDEBUG": "-all", "HOME": str(Path.home()), "PATH": "/usr/bin:/bin"}
    run_case(standalone_dir, [wine, str(host)], tmp_path, "square", "gauss-seidel", env=env, time_modes=("sum",))
