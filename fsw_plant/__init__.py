"""fsw_plant: the flexible forward-swept-wing aircraft model (Table 1, strip theory, mean axes)."""

from fsw_plant.aircraft import Aircraft, DataFileError, load_aircraft
from fsw_plant.model import (
    INPUTS,
    MEASUREMENTS,
    RIGID_STATES,
    SURFACES,
    linearize,
    linearize_batch,
)
from fsw_plant.parameters import ModelParameters, load_parameters

__all__ = [
    "INPUTS",
    "MEASUREMENTS",
    "RIGID_STATES",
    "SURFACES",
    "Aircraft",
    "DataFileError",
    "ModelParameters",
    "linearize",
    "linearize_batch",
    "load_aircraft",
    "load_parameters",
]
