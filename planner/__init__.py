"""wireplan planner: pure computation (curves, fairness, CBS, GNB, kinematics, timing).

Nothing in this package imports hardware or simulation code, except ``planner.cli``
which imports ``drivers`` and ``sim`` lazily.
"""

__version__ = "0.1.0"
