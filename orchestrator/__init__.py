"""Builds, validates and co-simulates the project's FMUs with FMPy: the `twolink` command.

models.py knows the project's FMU models and checks parameter values against their declarations;
master.py runs a system description; ssp.py writes and runs it as SSP; compare.py and metrics.py
reproduce the paper's comparison.
"""
