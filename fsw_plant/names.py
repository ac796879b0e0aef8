"""Named signals: where names sit in a model's state, input or output labels."""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def indices(labels: Sequence[str], names: Iterable[str], what: str = "signal") -> list[int]:
    """Positions of ``names`` in ``labels`` (in the order of ``names``); KeyError naming the
    first one ``labels`` lacks (``what``: 'input', 'output', ... for the message)."""
    position = {label: i for i, label in enumerate(labels)}
    try:
        return [position[name] for name in names]
    except KeyError as err:
        raise KeyError(f"no {what} {err.args[0]!r} among {', '.join(labels)}") from None
