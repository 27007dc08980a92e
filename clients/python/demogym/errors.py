"""Exceptions: server errors keep the server's code and message."""
from __future__ import annotations

from typing import Dict, Type


class DemogymError(Exception):
    """A failed demogym request; `code` is the server's Error.Code name
    ("INVALID_ARGUMENT", "NOT_FOUND", ...) and `message` its text."""

    code: str = "INTERNAL"

    def __init__(self, message: str, code: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        if code is not None:
            self.code = code

    def __str__(self) -> str:
        return f"{self.code}: {self.message}"


class InvalidArgumentError(DemogymError, ValueError):
    code = "INVALID_ARGUMENT"


class NotFoundError(DemogymError, LookupError):
    code = "NOT_FOUND"


class ResourceExhaustedError(DemogymError):
    code = "RESOURCE_EXHAUSTED"


class FailedPreconditionError(DemogymError):
    code = "FAILED_PRECONDITION"


class InternalError(DemogymError):
    code = "INTERNAL"


class ServerUnavailableError(DemogymError, TimeoutError):
    """No reply within the timeout, or the embedded server could not start."""
    code = "UNAVAILABLE"


_BY_CODE: Dict[str, Type[DemogymError]] = {
    cls.code: cls
    for cls in (InvalidArgumentError, NotFoundError, ResourceExhaustedError,
                FailedPreconditionError, InternalError)
}


def error_from_server(code: str, message: str) -> DemogymError:
    """The exception for a server's Reply.error."""
    return _BY_CODE.get(code, DemogymError)(message, code)
