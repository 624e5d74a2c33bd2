"""Errors every layer raises; the CLI and the API turn them into exit codes / HTTP statuses.

Only the API layer knows HTTP. The mapping it applies is:
``ParseError`` -> 400 (422 when it names a request field), ``RequestError`` -> 422,
``LimitExceeded`` -> 413, ``NotFound`` -> 404.
"""

from __future__ import annotations


def _rebuild(cls: type, message: str, state: dict) -> HomewindError:
    err = cls.__new__(cls)
    Exception.__init__(err, message)
    err.__dict__.update(state)
    return err


class HomewindError(Exception):
    """Base class of every error Homewind raises on purpose (never a bug).

    Picklable with every attribute (``file``, ``line``, ``field``, ...): an analysis that fails in
    a worker process reaches the API layer as the same error, with the same status and body.
    """

    code = "homewind_error"

    def __reduce__(self):
        return _rebuild, (type(self), str(self), dict(self.__dict__))

    def to_dict(self) -> dict:
        """The body of the ``error`` object in API responses."""
        return {"code": self.code, "message": str(self)}


class ParseError(HomewindError):
    """An input file could not be read.

    ``file`` is the name the user gave (never a server path), ``line`` is 1-based
    in the file as the user sees it (the ``sep=,`` line and the header count),
    ``column`` is the column's name as written in the header (or a 1-based index
    as a string when the file has no header).
    """

    code = "parse_error"

    def __init__(self, file: str, message: str, line: int | None = None, column: str | None = None):
        self.file = file
        self.message = message
        self.line = line
        self.column = column
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = self.file if self.line is None else f"{self.file}:{self.line}"
        col = f" column {self.column!r}:" if self.column is not None else ""
        return f"{where}:{col} {self.message}"

    def to_dict(self) -> dict:
        d = {"code": self.code, "message": str(self), "file": self.file}
        if self.line is not None:
            d["line"] = self.line
        if self.column is not None:
            d["column"] = self.column
        return d


class RawFlightRecordError(ParseError):
    """A raw (often encrypted) DJI binary flight record was given instead of a CSV."""

    code = "raw_flight_record"


class RequestError(HomewindError):
    """A request parameter is out of range or inconsistent (HTTP 422, CLI exit 2)."""

    code = "invalid_request"

    def __init__(self, message: str, field: str | None = None):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)

    def to_dict(self) -> dict:
        d = {"code": self.code, "message": str(self)}
        if self.field:
            d["field"] = self.field
        return d


class LimitExceeded(HomewindError):
    """An input is larger than a configured limit (HTTP 413)."""

    code = "limit_exceeded"

    def __init__(self, what: str, limit: int, unit: str, file: str | None = None):
        self.what, self.limit, self.unit, self.file = what, limit, unit, file
        prefix = f"{file}: " if file else ""
        super().__init__(f"{prefix}{what} exceeds the limit of {limit} {unit}")

    def to_dict(self) -> dict:
        d = {"code": self.code, "message": str(self), "limit": self.limit, "unit": self.unit}
        if self.file:
            d["file"] = self.file
        return d


class NotFound(HomewindError):
    """A stored object (flight, sample) does not exist (HTTP 404)."""

    code = "not_found"


def number(x: object) -> str:
    """A number as a person reads it in a message: ``inf``, ``12``, ``0.25``, ``4.4704e+307`` (10 digits at most).

    numpy scalars are formatted like Python floats (their ``repr``, ``np.float64(inf)``, never
    reaches a message); anything that is no number is ``str(x)``.
    """
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(x)
    if v != v:
        return "NaN"
    if v in (float("inf"), float("-inf")):
        return "inf" if v > 0 else "-inf"
    if v.is_integer() and abs(v) < 1e15:
        return str(int(v))
    return f"{v:.10g}"


class ClusterUnavailable(HomewindError):
    """The Dask scheduler given cannot be reached (the API answers 503, the CLI exits 2)."""

    code = "cluster_unavailable"
