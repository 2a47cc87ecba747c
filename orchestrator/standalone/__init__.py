"""The standalone FMUs: the plant and the controller as FMI 2.0 co-simulation FMUs whose binaries are C only.

`build.py` generates each FMU's modelDescription.xml and C tables from the pythonfmu slaves' declared
variables and builds the binaries; the C sources beside it are the model layers (plant_model.c,
controller_model.c, mpc_setup.c, checks.c: no FMI in them) and the FMI 2.0 glue (fmi2_glue.c).
"""
