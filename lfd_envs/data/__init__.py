"""Demonstration datasets: generation by the oracles, saving and loading."""

from lfd_envs.data.pouring import PouringDatabase, database_contexts, make_pouring_database
from lfd_envs.data.rhythmic import RhythmicDataset, cut_periods, cut_windows, make_rhythmic_dataset
from lfd_envs.data.storage import load_arrays, save_arrays
from lfd_envs.data.throwing import ThrowingDatabase, make_throwing_database, throwing_goals

__all__ = [
    "PouringDatabase",
    "database_contexts",
    "make_pouring_database",
    "RhythmicDataset",
    "cut_periods",
    "cut_windows",
    "load_arrays",
    "make_rhythmic_dataset",
    "save_arrays",
    "ThrowingDatabase",
    "make_throwing_database",
    "throwing_goals",
]
