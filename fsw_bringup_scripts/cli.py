"""Command-line helpers shared by the bringup tools."""

from __future__ import annotations

import argparse
import sys
from typing import NoReturn

#: The nodes a graph run can start (fsw_bringup_scripts.graph builds them).
NODES = ("plant", "sas", "injector", "gust", "scheduler")


class OneLineArgumentParser(argparse.ArgumentParser):
    """``ArgumentParser`` whose errors are one line, ``PROG: error: MESSAGE``, exit code 2."""

    def error(self, message: str) -> NoReturn:
        """Print ``PROG: error: MESSAGE`` to stderr (no usage block) and exit with code 2."""
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)
