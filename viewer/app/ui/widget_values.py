"""Values back from imgui's widgets (float32 inside) as the user set them. GL-free.

imgui holds every number as a float32: a colour field the user typed 0.9 into gives back
0.8999999761581421, and the fields nobody touched give back their value rounded to float32.
:func:`as_set` keeps each untouched component exactly as it was and turns a changed one into
the shortest decimal that rounds to the widget's float32, so the scene (and its saved file)
holds 0.9: the number the user typed or dragged to.
"""

from __future__ import annotations

import numpy as np


def shortest(value: float) -> float:
    """The shortest decimal whose float32 is float32(value): ``0.8999999761581421`` -> 0.9."""
    return float(str(np.float32(value)))


def _component(new, old):
    if isinstance(old, (int, float)) and not isinstance(old, bool) and np.float32(new) == np.float32(old):
        return old  # not changed in the widget (its float32 is the old value's)
    return shortest(new)


def as_set(new, old):
    """``new`` (a number or a sequence) from a widget that showed ``old``: unchanged
    components as they were, changed ones as :func:`shortest` gives them."""
    if isinstance(new, (list, tuple)):
        olds = list(old) if isinstance(old, (list, tuple)) and len(old) == len(new) else [None] * len(new)
        return tuple(_component(n, o) for n, o in zip(new, olds))
    return _component(new, old)
