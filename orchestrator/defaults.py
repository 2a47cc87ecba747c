"""The defaults the command, the API, the SPEC and the system files share, in one place (as python-control's
config.py keeps its own): an option or keyword left out takes its value from here."""
from pathlib import Path

FMU_DIR = Path("fmus")          # the folder of the built FMUs (twolink build --out)
RESULTS_DIR = Path("results")   # the comparison's folder (twolink compare --out)
MASTER = "gauss-seidel"         # the co-simulation ordering (cosim/description.py's MASTERS)
SSP_MASTER = "jacobi"           # SSP tools step Jacobi-fashion: export-ssp's ordering
CONTAINER_MASTER = "container"  # FMPy's container FMU steps Jacobi-fashion too: export-fmu's ordering
STEP = 0.01                     # s, the communication step (the paper's sampling time Ts)
STOP_TIME = 10.0                # s, the paper's run
REFERENCE = "square"            # the controller's built-in reference (controller_fmu/reference.py's kinds)
MAX_POINTS = 100_000            # a SPEC of more points is refused unless the caller allows more (--max-points)
CONNECT_TIMEOUT = 5.0           # s for a Dask scheduler to answer (--connect-timeout)

MASTERS = ("gauss-seidel", "jacobi", "container")  # the orderings a system can have (cosim/description.py)
