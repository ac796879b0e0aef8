"""A law change written as key/values and read back (pure): the same doubles, or a reason."""

from __future__ import annotations

import numpy as np
import pytest

from fsw_sas.designs import design_law
from fsw_sas.law_record import law_values, read_change


def test_a_change_reads_back_to_the_same_gains():
    law = design_law(1234.5, flexible=True)
    change = read_change(7_000_000, law.description, law_values(law, 1234.5, 0.5))
    assert change.t_ns == 7_000_000 and change.velocity_ft_s == 1234.5
    assert change.blend_time == 0.5 and change.law.description == law.description
    for name in ("G_y", "G_thetac", "feedthrough", "K_y", "K_u", "K_c"):
        np.testing.assert_array_equal(getattr(change.law, name), getattr(law, name))
    assert change.law.surfaces == law.surfaces
    assert change.law.measurements == law.measurements


@pytest.mark.parametrize(("key", "value", "reason"), [
    ("G_y", None, "lacks G_y"),
    ("G_y", "[1.0, 2.0]", "gains.G_y needs"),
    ("surfaces", '["elevator"]', "unknown names: elevator"),
    ("blend_time", "-1.0", "blend_time -1.0"),
    ("feedthrough", "not json", "gain change at t = 0.002000 s"),
])
def test_a_bad_change_names_what_is_wrong(key, value, reason):
    values = law_values(design_law(1000.0), 1000.0, 0.0)
    if value is None:
        del values[key]
    else:
        values[key] = value
    with pytest.raises(ValueError, match=reason):
        read_change(2_000_000, "x", values)
