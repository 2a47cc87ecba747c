"""The standalone FMUs (`twolink build --standalone [--fmi-version 3]`): the plant and the controller as FMI 2.0
(or 3.0) co-simulation FMUs whose binaries are C only.

The C lives in the project's C tree, `native/`; this package is its Python build.

- `build.py` (the one Python module): generates each FMU's modelDescription.xml and C header (generated.h) from
  the pythonfmu slaves' declared variables and builds the binaries (linux64; win64 with mingw-w64).
- The model layers, no FMI in them, behind model.h: plant_model.c and controller_model.c (around the compiled
  steps rk_native.c and step_native.c, through rk_setup.c; the arm's equations once in arm_model.h), mpc_setup.c (the controller's
  matrices), checks.c (the declared parameter rules and Python's messages), clock.c; the bench's do-nothing twin is
  orchestrator/bench/floor_model.c.
- configuration.c: a configured copy's defaults (resources/twolink_configuration.json of the SSP writer's copies),
  for any glue.
- The FMI 2.0 glue fmi2_glue.c and the FMI 3.0 glue fmi3_glue.c, siblings over instance.c (what they share:
  lifecycle, values, FMU states), each written as Reference-FMUs' (a state mask per call, one precondition at the
  top of every function), one file each for both models; build.py's fmi3_description translates the FMI 2.0
  description.
"""
