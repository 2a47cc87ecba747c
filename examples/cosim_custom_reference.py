"""A co-simulation through both FMUs with a reference of your own shape, under both masters.

    python examples/cosim_custom_reference.py [STOP_TIME]   # s, default 6 (or $TWOLINK_STOP_TIME)

The controller FMU's built-in reference is shaped by its parameters (`twolink parameters
FLMPCController` lists them): here a slow sine about a bent arm. The FMUs are built into
$TWOLINK_FMU_DIR (default: the repository's fmus/, wherever this runs from) if they are not there.
Writes custom_reference.csv into the current folder.
"""
import os
import sys
from pathlib import Path

from orchestrator import build_fmus, simulate

stop_time = float(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("TWOLINK_STOP_TIME", 6.0))
fmu_dir = Path(os.environ.get("TWOLINK_FMU_DIR", Path(__file__).resolve().parents[1] / "fmus"))
if not (fmu_dir / "FLMPCController.fmu").exists():
    build_fmus(fmu_dir)

shape = {"reference_amplitude[1]": 0.3, "reference_amplitude[2]": 0.6, "reference_period": 3.0,
         "reference_offset[1]": 0.2, "reference_offset[2]": -0.4}
for master in ("gauss-seidel", "jacobi"):  # jacobi: the torque one step late, delay compensation on
    result = simulate(fmu_dir, reference="sine", master=master, stop_time=stop_time,
                      controller={**shape, "lambda": 1e-4, "technique": "variable"})
    m = result.metrics
    print(f"{master:12s}  IAE q1 {m['iae_q1']:.3f}  q2 {m['iae_q2']:.3f} rad.s   "
          f"max |tau| asked {m['max_abs_tau_mpc1']:.0f}, {m['max_abs_tau_mpc2']:.0f} N.m")
print(f"wrote {result.save('custom_reference.csv')} ({len(result.frame)} rows, columns "
      f"{', '.join(result.frame.columns[:4])}, ...)")
