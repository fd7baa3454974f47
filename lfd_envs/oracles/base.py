"""The oracle protocol."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from lfd_envs.records import Demonstration


@runtime_checkable
class Oracle(Protocol):
    """A teacher that demonstrates a task at a requested context.

    Implementations execute their movement on a simulated robot (usually with
    :func:`lfd_envs.execute`), so the demonstration holds *recorded* states, as a
    kinesthetic demonstration would. Where a context cannot be achieved, an oracle
    returns its closest attempt and says so in ``info``.
    """

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """Demonstrate the task at ``context``; ``rng`` drives any human-like variability."""
        ...
