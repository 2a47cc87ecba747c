"""Builds, validates and co-simulates the project's FMUs with FMPy."""
