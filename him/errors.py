"""Exceptions raised by :mod:`him`, :mod:`teleop` and :mod:`sim_assets`.

Every error the package raises on purpose derives from :class:`HimError`, so callers can catch the
package's own failures with one clause. Errors about a *value* the caller passed also derive from
:class:`ValueError`, so code written against the standard library keeps working.

:class:`NotFittedYetError` is made when first asked for (PEP 562): it derives from scikit-learn's
``NotFittedError``, and importing scikit-learn takes about two seconds, which neither ``import him`` nor
the ``him`` command should wait for.
"""

from __future__ import annotations

import functools

__all__ = [
    "DataFormatError",
    "HimError",
    "InvalidInputError",
    "ModelCompatibilityError",
    "NotFittedYetError",  # noqa: F822 (made on first access, by __getattr__)
    "SimulationError",
]


class HimError(Exception):
    """Root of every error raised on purpose by this package."""


class InvalidInputError(HimError, ValueError):
    """An argument has a wrong value, shape, dtype or name; the message says what is allowed."""


class DataFormatError(HimError, ValueError):
    """A file or data set on disk is missing, corrupt, truncated or of another format."""


class ModelCompatibilityError(HimError, ValueError):
    """A saved model was written by an incompatible version, or is not a model at all."""


@functools.cache
def _not_fitted_yet_error() -> type[HimError]:
    from sklearn.exceptions import NotFittedError

    class NotFittedYetError(HimError, NotFittedError, RuntimeError):
        """A method that needs a fitted model was called before ``fit``.

        It is also scikit-learn's :class:`~sklearn.exceptions.NotFittedError` (itself a ``ValueError``
        and an ``AttributeError``), so scikit-learn's estimator checks and code that catches either keep
        working.
        """

    NotFittedYetError.__module__ = __name__
    NotFittedYetError.__qualname__ = "NotFittedYetError"
    return NotFittedYetError


def __getattr__(name: str) -> object:
    if name == "NotFittedYetError":
        cls = _not_fitted_yet_error()
        globals()[name] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class SimulationError(HimError, RuntimeError):
    """The physics simulation became unstable (MuJoCo warning, NaN or inf in the state)."""
