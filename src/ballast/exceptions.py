"""The one exception tree of ballast.

Every error ballast raises on purpose derives from :class:`BallastError`, so a
caller can catch them all without catching programming errors.
"""


class BallastError(Exception):
    """Base class of every error ballast raises on purpose."""


class ScenarioError(BallastError, ValueError):
    """A scenario file or value is malformed or physically impossible.

    The message is one line naming the source, the field and what is allowed.
    """


class MissingExtraError(BallastError, ImportError):
    """An optional dependency is not installed; the message names the extra."""


class OutputError(BallastError, OSError):
    """An output directory cannot be written (for example, the path is a file)."""


class NumericalError(BallastError, ArithmeticError):
    """A numerical invariant broke, e.g. a non-positive total vertical force."""


class LeavesGroundError(NumericalError):
    """A motion that was run (an online controller's executed motion) throws the robot off
    the ground: it has no ZMP, so no plan can be written. An infeasible result (exit 3),
    not a bug; the message says where and what to change."""
