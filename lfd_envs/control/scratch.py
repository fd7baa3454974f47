"""Per-model scratch arrays, so that the controllers allocate nothing at every physics step."""

from __future__ import annotations

import weakref

import mujoco
import numpy as np


class Scratch:
    """Arrays sized for one model: a (6, nv) Jacobian and ``M^-1 J^T``, two nv vectors."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.jac = np.zeros((6, model.nv))
        self.minv_jt = np.zeros((6, model.nv))
        self.vector = np.zeros(model.nv)
        self.product = np.zeros(model.nv)


_SCRATCH: weakref.WeakKeyDictionary[mujoco.MjModel, Scratch] = weakref.WeakKeyDictionary()


def scratch(model: mujoco.MjModel) -> Scratch:
    """The scratch arrays of ``model`` (created on first use, freed with the model)."""
    arrays = _SCRATCH.get(model)
    if arrays is None:
        arrays = _SCRATCH[model] = Scratch(model)
    return arrays
