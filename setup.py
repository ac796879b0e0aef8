"""Setuptools hooks that pyproject.toml cannot express: the ament index as wheel data files.

``ros2 run PKG EXE`` finds ``<prefix>/lib/PKG/EXE`` through the marker
``<prefix>/share/ament_index/resource_index/packages/PKG`` and runs it only if it is
executable. The files live under ``ament/`` and are installed relative to the install prefix
(``sys.prefix`` of a virtual environment, or the prefix pip installs into).

pip keeps the executable bit of a wheel entry when extracting data files, and setuptools'
``install_data`` copies the bit from the source file, but a checkout or an sdist unpacked
without file modes (``core.fileMode=false``, some archivers) would lose it silently.
``InstallAmentData`` therefore sets mode 0755 on every file installed under ``lib/`` before
the wheel is zipped, so the installed executables do not depend on the source's file modes.
"""

from __future__ import annotations

import os
from pathlib import Path

from setuptools import setup
from setuptools.dist import Distribution

AMENT = Path("ament")
PACKAGES = ("fsw_plant", "fsw_sas", "fsw_gust")
#: The ``install_data`` command class setuptools would use (setuptools ships no public module
#: for it, so ask a Distribution).
INSTALL_DATA = Distribution().get_command_class("install_data")


def ament_data_files() -> list[tuple[str, list[str]]]:
    """The (install directory, [source files]) pairs of the ament index for PACKAGES."""
    files = [
        (
            "share/ament_index/resource_index/packages",
            [(AMENT / "resource_index" / "packages" / p).as_posix() for p in PACKAGES],
        )
    ]
    for pkg in PACKAGES:
        files.append((f"share/{pkg}", [(AMENT / pkg / "package.xml").as_posix()]))
        executables = sorted(p.as_posix() for p in (AMENT / pkg / "lib").iterdir() if p.is_file())
        files.append((f"lib/{pkg}", executables))
    return files


class InstallAmentData(INSTALL_DATA):
    """``install_data`` that makes every installed ``lib/<pkg>/<exe>`` executable (0755)."""

    def run(self) -> None:
        super().run()
        root = Path(self.install_dir)
        for output in self.get_outputs():
            path = Path(output)
            if path.is_file() and path.relative_to(root).parts[0] == "lib":
                os.chmod(path, 0o755)


setup(data_files=ament_data_files(), cmdclass={"install_data": InstallAmentData})
