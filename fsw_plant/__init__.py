"""fsw_plant: the flexible forward-swept-wing aircraft model (Table 1, strip theory, mean axes).

The names below are loaded on first use, so that importing a submodule (the graph's contract,
the plant node) does not import the model and python-control with it.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Aircraft": "fsw_plant.aircraft", "DataFileError": "fsw_plant.aircraft",
    "load_aircraft": "fsw_plant.aircraft",
    "INPUTS": "fsw_plant.model", "MEASUREMENTS": "fsw_plant.model",
    "RIGID_STATES": "fsw_plant.model", "SURFACES": "fsw_plant.model",
    "linearize": "fsw_plant.model", "linearize_batch": "fsw_plant.model",
    "ModelParameters": "fsw_plant.parameters", "load_parameters": "fsw_plant.parameters",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> object:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'fsw_plant' has no attribute {name!r}")
