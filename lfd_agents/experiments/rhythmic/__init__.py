"""Rhythmic skills (thesis chapter 3): Fourier movement primitives against ProMP mixtures.

:mod:`~lfd_agents.experiments.rhythmic.methods` holds the computations (Table 3.1's
heat-map KL divergences, the non-aligned toys of Fig. 3.3, the limit cycles of
Figs. 3.5-3.7, 3.10 and 3.11, wiping on the robot), :mod:`~.study` registers the
experiments ``table-3.1``, ``fig-3.3``, ``limit-cycles`` and ``wiping-robot`` with
their runs and summaries, and :mod:`~.figures` draws them.
"""
