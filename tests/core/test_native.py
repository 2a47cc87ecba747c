"""The plant's compiled Runge-Kutta step (native/rk_native.c) against the pure-Python step, the reference."""
import math
import subprocess
import sys
import zipfile

import pytest

from plant_fmu import native
from plant_fmu.integrators import FixedStepIntegrator
from plant_fmu.model import ArmParameters, acceleration_law

COEFFICIENTS = ArmParameters(m2=6.0, lc2=0.45).coefficients()


def trajectories(lib, method, substeps, x0, steps=1000):
    """(Python, C) states over `steps` steps of 10 ms under a varying torque, beyond the actuators' limits."""
    python = FixedStepIntegrator(acceleration_law(COEFFICIENTS), method, substeps)
    compiled = FixedStepIntegrator(acceleration_law(COEFFICIENTS), method, substeps, COEFFICIENTS, lib)
    assert not python.native
    x = y = x0
    xs, ys = [], []
    for k in range(steps):
        tau = (350.0 * math.sin(0.01 * k), -180.0 * math.cos(0.013 * k))
        x, y = python.step(x, *tau, 0.01), compiled.step(y, *tau, 0.01)
        xs.append(x)
        ys.append(y)
    assert compiled.native
    return xs, ys


@pytest.mark.parametrize("method, substeps", [("rk8", 1), ("rk8", 3), ("rk4", 10)])
@pytest.mark.parametrize("x0", [(math.pi - 0.5, 0.0, math.pi + 0.3, 0.0), (0.5, 2.0, -0.3, -7.0)])
def test_compiled_step_gives_the_python_steps_bits_over_10_s(lib, method, substeps, x0):
    """Bit for bit by construction, on any CPU: the same IEEE double operations in the same order (Python floats,
    no BLAS; C without fused multiply-adds, -ffp-contract=off), and sin and cos from the same libm, the one the
    process loaded, which Python's math module calls too."""
    python, compiled = trajectories(lib, method, substeps, x0)
    assert compiled == python  # bit for bit, every state of 10 s


def test_non_finite_state_raises(lib):
    compiled = FixedStepIntegrator(acceleration_law(COEFFICIENTS), "rk8", 1, COEFFICIENTS, lib)
    with pytest.raises(ArithmeticError, match="non-finite"):
        compiled.step((0.0, 1e200, 1.0, -1e200), 0.0, 0.0, 0.01)


def test_a_library_that_does_not_load_means_the_python_step(tmp_path):
    (tmp_path / native.LIBRARY_NAME).write_text("not a shared library")
    assert native.load(tmp_path / native.LIBRARY_NAME) is None
    assert native.load(tmp_path / "missing.so") is None
    integrator = FixedStepIntegrator(acceleration_law(COEFFICIENTS), "rk8", 1, COEFFICIENTS, None)
    assert integrator.step((0.1, 0.0, 0.2, 0.0), 1.0, 1.0, 0.01) and not integrator.native


def test_the_fmus_bundle_the_library_beside_the_packages(fmu_dir, lib):
    for fmu in ("TwoLinkPlant.fmu", "FLMPCController.fmu"):
        names = zipfile.ZipFile(fmu_dir / fmu).namelist()
        assert f"resources/{native.LIBRARY_NAME}" in names and "resources/plant_fmu/native.py" in names


def test_switched_off_or_pointed_at_a_library_by_the_environment(tmp_path, lib):
    code = "from plant_fmu import native; print(native.library() is None)"
    for value, expected in (("0", "True"), (lib._name, "False"), (str(tmp_path / "missing.so"), "True")):
        out = subprocess.run([sys.executable, "-c", code], env={"TWOLINK_NATIVE": value, "PATH": ""},
                             capture_output=True, text=True, cwd=tmp_path)
        assert out.stdout.strip() == expected, out.stderr


def test_the_fmu_runs_the_compiled_step_even_where_plant_fmu_came_from_the_checkout(fmu_dir, lib):
    """In the twolink process plant_fmu is the checkout's (no library beside it): the FMU's resources are searched."""
    code = ("import plant_fmu.native as n, sys\n"
            "from orchestrator.cosim.instance import FmuInstance\n"
            "assert n.library() is None\n"
            f"fmu = FmuInstance({str(fmu_dir / 'TwoLinkPlant.fmu')!r}, 'plant').initialize()\n"
            "print(n.library() is not None)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.stdout.strip() == "True", out.stderr
