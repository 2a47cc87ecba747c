"""The FL-CMBPC controller: a pure-Python core and its FMU adapter.

- core.py: ControllerSettings (declared once) and FlMpcController: FL (21), prediction (6), the techniques
  (13)-(16), the QP, the safe torque;
- prediction.py (eq. 4, 6), mappings.py (eq. 10, 12, exact), qp.py and nnls.py (the QP solvers),
  reference.py (ReferenceSettings and the built-in references);
- flmpc_controller_slave.py: the pythonfmu adapter (the only module here that knows FMI).

The public API (no FMI): ControllerSettings, FlMpcController and what its step returns (ControlOutput,
Status); ReferenceSettings and ReferenceGenerator, the built-in references.
"""
from controller_fmu.core import ControllerSettings, ControlOutput, FlMpcController, Status
from controller_fmu.reference import ReferenceGenerator, ReferenceSettings

__all__ = ["ControllerSettings", "FlMpcController", "ControlOutput", "Status", "ReferenceSettings",
           "ReferenceGenerator"]
