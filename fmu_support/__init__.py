"""FMI glue both FMUs bundle: the pythonfmu base class (units, InitialUnknowns, never raising) and
the variable declarations it registers. Nothing here knows the arm or the controller."""
