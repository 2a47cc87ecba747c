"""The environment a tool that is not a Python process needs to run the project's FMUs.

A pythonfmu FMU's binary embeds CPython without linking libpython, and the
interpreter it starts is not the project's environment. Each setting below was
found necessary on Linux by running the FMUs from a C host (tests/fmu/test_c_host.py,
docs/other_tools.md):

- LD_PRELOAD: the binary leaves every Python symbol undefined; without libpython
  loaded first dlopen fails ("undefined symbol: _Py_NoneStruct").
- PYTHONHOME: the standard library. pythonfmu names the embedded interpreter
  "./PythonFMU", so without it the library is searched from the tool's working
  directory upward: started in /usr/bin, the FMU takes the system's
  /usr/lib/python3.11 and fails ("No module named 'math'", fmi2Fatal).
- PYTHONPATH: the environment's site-packages. The embedded interpreter is not a
  venv: without it the base interpreter's packages are imported (other versions, or
  missing: ModuleNotFoundError and fmi2Fatal at fmi2Instantiate).
- PYTHONNOUSERSITE: keeps the user's ~/.local packages out, as the venv does.
- LC_CTYPE: Python's own executable coerces the C locale to UTF-8 (PEP 538), the
  embedded interpreter does not: under the C locale an FMU extracted to a path with
  non-ASCII characters fails at fmi2Instantiate with a UnicodeEncodeError.
"""
from __future__ import annotations

import os
import site
import sys
import sysconfig
from pathlib import Path

from orchestrator.errors import UserError


def libpython_path() -> Path:
    """The shared libpython of the running interpreter, e.g. .../lib/libpython3.11.so.1.0."""
    if not sys.platform.startswith("linux"):
        raise UserError(f"host environment: only Linux is supported, not {sys.platform}")
    name = f"libpython{sysconfig.get_config_var('LDVERSION')}.so.1.0"
    libdir = Path(sysconfig.get_config_var("LIBDIR"))
    candidates = [libdir / name, libdir / (sysconfig.get_config_var("MULTIARCH") or "") / name]
    for path in candidates:
        if path.is_file():
            return path
    raise UserError(f"host environment: {name} not found in {libdir}: {sys.executable} has no shared "
                    "libpython (build Python with --enable-shared or install its libpython package)")


def site_packages() -> list[str]:
    """The running environment's site-packages folders, in sys.path order."""
    folders = site.getsitepackages()
    if site.ENABLE_USER_SITE and site.getusersitepackages() in sys.path:
        folders.append(site.getusersitepackages())
    return [folder for folder in dict.fromkeys(folders) if os.path.isdir(folder)]


def python_home() -> str:
    """PYTHONHOME of the interpreter the environment is based on (prefix[:exec_prefix])."""
    if sys.base_exec_prefix == sys.base_prefix:
        return sys.base_prefix
    return f"{sys.base_prefix}{os.pathsep}{sys.base_exec_prefix}"


def host_environment() -> dict[str, str]:
    """The variables a non-Python host process needs to run the FMUs with this interpreter's packages."""
    return {
        "LD_PRELOAD": str(libpython_path()),
        "PYTHONHOME": python_home(),
        "PYTHONPATH": os.pathsep.join(site_packages()),
        "PYTHONNOUSERSITE": "1",
        "LC_CTYPE": "C.UTF-8",
    }


def _sh_quote(value: str) -> str:
    return "'" + value.replace("'", "'\\''") + "'"


def format_host_environment(env: dict[str, str], shell: str = "sh") -> str:
    """`export NAME='value'` lines to paste into a POSIX shell (sh, bash, zsh)."""
    if shell != "sh":
        raise UserError(f"shell {shell!r}: only 'sh' (POSIX sh, bash, zsh) is supported")
    return "\n".join(f"export {name}={_sh_quote(value)}" for name, value in env.items())
