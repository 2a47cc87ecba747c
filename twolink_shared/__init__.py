"""What every FMU bundles: the settings declared once, free of FMI (declarations.py), and the pythonfmu
glue over them (variable.py: variables with units and ranges; slave.py: the base class that writes units
and InitialUnknowns and never raises). Nothing here knows the arm or the controller; importing this
package imports neither pythonfmu nor numpy (the core imports declarations.py alone)."""
