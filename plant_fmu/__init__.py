"""The two-link arm of the paper (eq. 17-18, Table 1) and its FMU adapter.

- model.py: the arm's parameters (ArmParameters, declared with units) and equations, the only place they live;
- integrators.py: one communication step with the torque held (rk8, rk4, dop853);
- plant.py: the actuators and the plant's other settings (PlantSettings), Plant;
- twolink_plant_slave.py: the pythonfmu adapter (the only module here that knows FMI).

The public API: ArmParameters, PlantSettings and Plant (no FMI).
"""
from plant_fmu.model import ArmParameters
from plant_fmu.plant import Plant, PlantSettings

__all__ = ["ArmParameters", "PlantSettings", "Plant"]
