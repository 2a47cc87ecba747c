"""The README's study figures and their cell tables, from a finished (or partial) paper-claim sweep.

Run: .venv/bin/python benchmarks/paper_claim_figures.py STUDY_DIR [--out docs/figures]
(after `twolink sweep examples/paper-claim.toml --out STUDY_DIR --workers 2`)
"""
import argparse
from pathlib import Path

from orchestrator.studies.sweep.plot import plot_sweep

T, M = "controller.technique", "controller.mapping"
FIGURES = {  # name: (x, y, metric, facets, where, baseline)
    "sweep_variable_vs_tech1": ("controller.Nu", "controller.lambda", "iae", [M, "controller.tail"],
                                [f"{T}=variable"], f"{T}=tech1"),
    "sweep_variable_vs_tech2": ("controller.Nu", "controller.lambda", "iae", [M, "controller.tail"],
                                [f"{T}=variable"], f"{T}=tech2"),
    "sweep_variable_vs_tech1_mass": ("plant.m2.scale", "controller.Nu", "iae", [M, "controller.tail"],
                                     [f"{T}=variable"], f"{T}=tech1"),
    "sweep_exact_vs_decoupled": ("controller.Nu", "controller.lambda", "iae", [T, "controller.tail"],
                                 [f"{M}=exact"], f"{M}=decoupled"),
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("study")
    parser.add_argument("--out", default="docs/figures")
    args = parser.parse_args()
    out = Path(args.out)
    for name, (x, y, metric, facets, where, baseline) in FIGURES.items():
        print(plot_sweep(Path(args.study), x, y, metric, facets, where, baseline, out=out / f"{name}.png",
                         table_path=out / f"{name}.csv"))


if __name__ == "__main__":
    main()
