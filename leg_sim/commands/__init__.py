"""Subcommands of the ``leg-sim`` console script (see :mod:`leg_sim.cli`)."""
