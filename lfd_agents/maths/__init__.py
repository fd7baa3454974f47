"""Pure mathematics the primitives and learners build on, as module-level functions.

Gaussian-mixture conditioning and entropy bounds (:mod:`~lfd_agents.maths.mixtures`),
Student-t mixtures and the epistemic moment matching of thesis chapter 4
(:mod:`~lfd_agents.maths.student_t`), the search over contexts (grid, uniform, TPE:
:mod:`~lfd_agents.maths.search`) and chapter 3's metrics (heat-map KL divergences,
limit-cycle distances: :mod:`~lfd_agents.maths.metrics`). Shapes are in the
docstrings; everything is tested on its own against closed forms or brute force.
"""
