"""The exceptions the engine raises, with what the C++ side knows about each failure as attributes.

::

    Exception
    └── finger_lq.Error                  every error of the engine
        ├── finger_lq.InvalidArgument    also a ValueError: bad input (a size, a sign, NaN, a task key)
        └── finger_lq.NumericalError     also a RuntimeError: valid-looking input the numerics cannot serve

They are the C++ engine's ``finger_lq::InvalidArgument`` and ``finger_lq::NumericalError``
(``cpp/include/finger_lq/errors.hpp``), raised from every call into ``finger_lq._core``. Since they
subclass ValueError and RuntimeError, ``except ValueError`` and ``except RuntimeError`` still catch them.
An error the bindings raise before the engine is called (a wrong type: TypeError) is not one of them.
"""
from typing import Optional

__all__ = ["Error", "InvalidArgument", "NumericalError"]


class Error(Exception):
    """Base of the engine's errors: ``except finger_lq.Error`` catches both kinds."""


class InvalidArgument(Error, ValueError):
    """Bad input: a wrong size, a non-positive length or mass, NaN/Inf, an unknown option, a bad task key.

    The message names the function or field, what was expected and what came.

    Attributes:
        field: the offending field, argument or task-file key as the message names it (``"masses"``,
            ``"x"``, ``"timing.dt"``, ``"model.masses"``), or None where the engine names none.
    """

    def __init__(self, message: str, field: Optional[str] = None):
        super().__init__(message)
        self.field = field


class NumericalError(Error, RuntimeError):
    """A numerical failure on valid-looking input: a rank loss, a factorisation that fails, a non-finite result.

    Attributes:
        quantity: what failed (``"J_Phi"``, ``"Gamma"``, ``"G"``, ``"T"``, ``"Rbar"``, ...), or None where
            the engine names nothing.
        rank: for a rank loss, the rank found; else None.
        expected_rank: for a rank loss, the rank needed; else None.
    """

    def __init__(self, message: str, quantity: Optional[str] = None, rank: Optional[int] = None,
                 expected_rank: Optional[int] = None):
        super().__init__(message)
        self.quantity = quantity
        self.rank = rank
        self.expected_rank = expected_rank
