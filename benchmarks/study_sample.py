"""The wall time of the study of docs/studies.md (examples/paper-claim.toml, 3456 points of 10 s), estimated from a
sample of its points: every --every-th point of the SPEC, run one after the other in one sweep runner (the
PointRunner of `twolink sweep`), for each way of running it:

- pythonfmu: the pythonfmu FMUs of --fmu-dir, the SPEC's master (Gauss-Seidel), as the study ran;
- standalone: the standalone FMUs of --standalone-dir, the same master (the same numbers within 2.1e-11 rad);
- container: the standalone FMUs inside FMPy's container FMU (`master = "container"`: Jacobi with the controller's
  delay compensation, so another study's numbers, not the same points).

Each point is timed by this process's CPU time (the runner runs in it): on a machine shared with other
jobs its wall time says more about them. It prints, for each, the sample's points per CPU second on one worker
and the study's estimated wall time on 1 or 2 workers of an otherwise idle machine: the sample's mean point time x
3456, divided on 2 workers by --scaling, the speed-up of `twolink sweep` with 2 workers over 1 (`twolink bench`'s;
it was divided by the 2 workers as well before, which halved the estimates). Not a test: a measurement; the
study's own wall time is measured by running it (docs/studies.md).
Run: .venv/bin/python benchmarks/study_sample.py --fmu-dir fmus --standalone-dir fmus-c [--every 72]
"""
import argparse
import time
from dataclasses import replace
from pathlib import Path

from orchestrator.studies.sweep.spec import load_spec
from orchestrator.studies.sweep.worker import PointRunner

SPEC = Path(__file__).resolve().parents[1] / "examples" / "paper-claim.toml"


def sample_seconds(fmu_dir: Path, points, master: str | None) -> list[float]:
    """CPU seconds of each point (a fresh runner, loaded once), with the SPEC's master or `master`."""
    runner = PointRunner(fmu_dir)
    try:
        seconds = []
        for point in points:
            request = point.request() if master is None else replace(point, master=master).request()
            start = time.process_time()
            row = runner.run(request)
            seconds.append(time.process_time() - start)
            if row["status"] != "ok":
                raise SystemExit(f"point {point.key}: {row['status']}")
        return seconds
    finally:
        runner.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=Path("fmus"))
    parser.add_argument("--standalone-dir", type=Path, required=True)
    parser.add_argument("--every", type=int, default=72, help="run every N-th point of the SPEC (default 72: 48)")
    parser.add_argument("--workers", type=int, choices=(1, 2), default=2)
    parser.add_argument("--scaling", type=float, default=1.8, help="2 workers / 1, over the whole command")
    args = parser.parse_args()
    spec = load_spec(SPEC)
    points = spec.points[::args.every]
    print(f"{len(points)} of the {len(spec.points)} points of {SPEC.name} (every {args.every}th), one worker")
    for name, fmu_dir, master in (("pythonfmu", args.fmu_dir, None), ("standalone", args.standalone_dir, None),
                                  ("container", args.standalone_dir, "container")):
        seconds = sample_seconds(fmu_dir, points, master)
        mean = sum(seconds) / len(seconds)
        study = mean * len(spec.points) / (args.scaling if args.workers == 2 else 1.0)
        print(f"{name:<11} {1 / mean:6.1f} points/s, {mean * 1e3:7.1f} ms CPU a point: the study on {args.workers} "
              f"workers about {study / 60:.1f} min")


if __name__ == "__main__":
    main()
