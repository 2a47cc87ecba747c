"""An FMU instantiated, initialized and stepped once, in a child process: what `twolink validate` adds to FMPy's checks.

FMPy's validation reads modelDescription.xml only; an FMU whose binary is corrupt, missing or
not loadable, or whose slave fails at instantiation, passes it. The child process keeps a crash
inside the FMU (pythonfmu can take its host down) from taking the validating process with it.

    python -m orchestrator.cosim.probe FILE.fmu TOKEN  # prints REPORT TOKEN and exits 0, or 1 with the problem
                                                       # as the last line of stderr
"""
from __future__ import annotations

import os
import secrets
import signal
import subprocess
import sys
from pathlib import Path

REPORT = "twolink-probe: stepped"  # the child's last line, with the parent's token
PROBE_TIMEOUT = 120.0  # s: loading imports the slave's packages (numpy, scipy, cvxpy) in a fresh interpreter


def probe_problems(path: Path, timeout: float = PROBE_TIMEOUT) -> list[str]:
    """[] if the FMU at `path` loads and steps once in a child process that then says so (a random token on
    its stdout: a binary that ends the process early, even with exit status 0, has not); else the problem."""
    token = secrets.token_hex(16)
    try:
        result = subprocess.run([sys.executable, "-m", "orchestrator.cosim.probe", os.path.abspath(path), token],
                                capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return [f"instantiating and stepping it once did not finish in {timeout:g} s (killed)"]
    if result.returncode == 0:
        if f"{REPORT} {token}" in result.stdout.splitlines():
            return []
        return ["instantiating and stepping it once ended the process early (exit status 0 before the step "
                "reported back)"]
    if result.returncode < 0:
        name = signal.Signals(-result.returncode).name
        return [f"instantiating and stepping it once crashed the process ({name})"]
    lines = result.stderr.strip().splitlines()
    return [f"cannot be instantiated and stepped: {lines[-1] if lines else f'exit status {result.returncode}'}"]


def step_once(path: Path):
    """Instantiate, initialize and step the FMU once by its default experiment's step (else 0.01 s)."""
    from orchestrator.cosim.fmi3 import open_instance

    with open_instance(path, "probe") as fmu:
        fmu.initialize()
        experiment = fmu.description.defaultExperiment
        step = float(experiment.stepSize) if experiment is not None and experiment.stepSize else 0.01
        fmu.do_step(0.0, step)


def main(argv: list[str]) -> int:
    try:
        step_once(Path(argv[0]))
    except Exception as error:  # the parent reports it; a traceback would not help a user
        print(f"{error}" if str(error) else type(error).__name__, file=sys.stderr)
        return 1
    print(f"{REPORT} {argv[1]}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
