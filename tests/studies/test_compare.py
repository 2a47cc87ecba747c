"""The paper's comparison from Python (orchestrator.compare) leaves the caller's matplotlib as it was."""
import subprocess
import sys

CALLER = """
import sys
import matplotlib
matplotlib.use("svg")  # a notebook's or a script's own backend
from orchestrator import compare
written = compare(sys.argv[1], sys.argv[2], stop_time=0.02)
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, len(written))
"""


def test_compare_keeps_the_caller_s_backend_and_pyplot_untouched(fmu_dir, tmp_path):
    out = subprocess.run([sys.executable, "-c", CALLER, str(fmu_dir), str(tmp_path / "results")],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["svg", "False", "6"]
