"""hqp: hierarchical quadratic programming for robot whole-body control,
with continuous task transitions. The names mirror the C++ library's."""

from ._hqp import *  # noqa: F401,F403
from ._hqp import __doc__  # noqa: F401
