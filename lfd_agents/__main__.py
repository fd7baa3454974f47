"""``python -m lfd_agents``: the ``lfd`` command."""

from lfd_agents.cli import entry_point

entry_point()
