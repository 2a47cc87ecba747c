"""Builds the project's FMUs with pythonfmu."""
from __future__ import annotations

from pathlib import Path

from pythonfmu import FmuBuilder

ROOT = Path(__file__).resolve().parent.parent
PLANT_FMU = "TwoLinkPlant.fmu"
CONTROLLER_FMU = "FLMPCController.fmu"

# FMU file name -> (slave script, packages bundled into the FMU's resources)
FMU_SOURCES = {
    PLANT_FMU: ("plant_fmu/twolink_plant_slave.py", ("plant_fmu", "fmu_support", "declarations")),
    # The controller's FL uses the arm's equations: it bundles plant_fmu too.
    CONTROLLER_FMU: ("controller_fmu/flmpc_controller_slave.py", ("controller_fmu", "plant_fmu", "fmu_support", "declarations")),
}


def build_fmus(out_dir: Path) -> list[Path]:
    """Build every FMU of the project into out_dir; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    built = []
    for name, (script, packages) in FMU_SOURCES.items():
        target = out_dir / name
        FmuBuilder.build_FMU(ROOT / script, dest=target,
                             project_files=[ROOT / package for package in packages])
        built.append(target)
    return built
