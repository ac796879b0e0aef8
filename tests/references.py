"""Reference values the tests share: the stick model the gust node injects by default."""

from __future__ import annotations

from fsw_plant.paper import STICK_VARIANCE
from fsw_plant.parameters import load_parameters

#: Keyword arguments of ``fsw_gust.stick.stick_noise`` for the gust node's default stick: the
#: paper's V and the fitted tau_n (the stick the SAS is designed for).
STICK = {"variance": STICK_VARIANCE, "tau": load_parameters().stick_time_constant}
