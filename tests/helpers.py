"""What several test files share (fixtures are in conftest.py)."""
import subprocess
import sys


def twolink(*args, cwd=None, timeout=600):
    """The `twolink` command in a subprocess (a fresh interpreter, as a user runs it)."""
    return subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)
