"""What several test files share (fixtures are in conftest.py)."""
import math
import subprocess
import sys

import numpy as np

EPS = float(np.finfo(float).eps)


def twolink(*args, cwd=None, timeout=600):
    """The `twolink` command in a subprocess (a fresh interpreter, as a user runs it)."""
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


class Bound:
    """The bound on the difference of the compiled and the Python controller step (its derivation:
    tests/core/test_controller_native.py's docstring), for the Python controller `python` right after its step:
    2 n eps cond(Gamma) (s + |v - v0|) on the moves, ||beta|| times that on the torques."""

    def __init__(self, python):
        self.python = python
        c, s = python.settings.arm.coefficients(), python.settings
        self.condition = math.sqrt(np.linalg.cond(python._solver.metric))  # W = (Gamma^T Gamma)^-1
        self.beta_norm = max(c.H11, c.H22) + abs(c.H12)
        self.terms = max(python._minimum_gain.shape[1], 4 * s.Nu)

    def moves(self) -> float:
        """The bound on |v_python - v_compiled| of the step just made."""
        gain, reference_and_state = self.python._minimum_gain, self.python._reference_and_state
        v0 = gain @ reference_and_state
        v = np.ravel(self.python.state()["previous_moves"])
        scale = np.max(np.abs(gain) @ np.abs(reference_and_state)) + np.max(np.abs(v - v0))
        return 2 * self.terms * EPS * self.condition * scale

    def of(self, field: str, value: float, moves: float) -> float:
        """The bound on one output (FIELDS) of value `value`, given the moves' bound."""
        if field.startswith("tau"):
            return self.beta_norm * moves + 4 * EPS * abs(value)
        return moves + 4 * EPS * abs(value)
