"""Multipart uploads: read the form within the limits, coerce the fields, parse the flight.

The body has already been size-checked while streaming (:class:`homewind.api.guards.BodyLimit`);
here the row limit is applied per file and every field is coerced with an error naming
it. A client's file name is only a label: it is reduced to its last path component and
never used to build a path (files are stored by sha256).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

from starlette.datastructures import UploadFile
from starlette.requests import Request

from homewind.errors import LimitExceeded, RequestError
from homewind.service.defaults import AIRFLOW_CHOICES
from homewind.service.flights import load_flight, parse_start_utc

FILE_FIELDS = ("log", "anemometer")
TEXT_FIELDS = (
    "name",
    "mapping",
    "clock_offset_s",
    "orientuv",
    "airflow",
    "utc_offset_h",
    "strip_location",
    "anemometer_order",
    "anemometer_rate_hz",
    "anemometer_start_utc",
    "request",
)
ORIENTUV = ("std", "ati", "otsm")
MAX_NAME_CHARS = 200  # a flight's display name (the upload form's maxLength)
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off", "")


def safe_name(name: str | None, default: str) -> str:
    """A display label from a client file name: last path component, printable, <= 200 chars."""
    name = (name or "").replace("\\", "/").rsplit("/", 1)[-1]
    name = re.sub(r"[\x00-\x1f\x7f]", "", name).strip()
    return name[:200] or default


@dataclass
class UploadForm:
    """A parsed upload: file bytes and names, and the load options for ``load_flight``."""

    log: bytes
    log_name: str
    anemometer: bytes | None = None
    anemometer_name: str | None = None
    name: str | None = None
    strip_location: bool = False
    request: dict | None = None
    options: dict = field(default_factory=dict)

    def load_params(self) -> dict:
        """The options as stored with the flight (for the reproducible bundle)."""
        return {"log_name": self.log_name, "anemometer_name": self.anemometer_name, **self.options}

    def inputs(self) -> dict[str, bytes]:
        """Role -> bytes of the uploaded files."""
        d = {"log": self.log}
        if self.anemometer is not None:
            d["anemometer"] = self.anemometer
        return d


def _float(form, key: str) -> float | None:
    raw = form.get(key)
    if raw is None or str(raw).strip() == "":
        return None
    try:
        value = float(str(raw))
    except ValueError:
        raise RequestError(f"expected a number, got {str(raw)[:40]!r}", field=key) from None
    if value != value or value in (float("inf"), float("-inf")):
        raise RequestError("expected a finite number", field=key)
    return value


def _json_or_text(raw: str, key: str):
    raw = raw.strip()
    if raw.startswith(("{", "[")):
        try:
            return json.loads(raw)
        except json.JSONDecodeError as exc:
            from homewind.ingest.mapped import json_error_message  # ingest loads pandas: on error only

            what = "column mapping" if key == "mapping" else key
            raise RequestError(json_error_message(exc, what), field=key) from None
    return raw


def _check_rows(data: bytes, file: str, max_rows: int) -> None:
    # lines end with \n, \r\n or a lone \r (old Mac saves, which the parsers read): count the commoner
    ends = max(data.count(b"\n"), data.count(b"\r"))
    lines = ends + (0 if data.endswith((b"\n", b"\r")) or not data else 1)
    if lines > max_rows:
        raise LimitExceeded("rows", max_rows, "lines", file=file)


async def read_upload(request: Request, *, max_rows: int) -> UploadForm:
    """Read and check the multipart form of ``request`` (fields: see FILE_FIELDS/TEXT_FIELDS)."""
    content_type = request.headers.get("content-type", "")
    if not content_type.startswith("multipart/form-data"):
        raise RequestError("expected a multipart/form-data body with a 'log' file", field="log")
    form = await request.form(max_files=len(FILE_FIELDS), max_fields=len(TEXT_FIELDS) + 4)
    try:
        unknown = sorted(set(form.keys()) - set(FILE_FIELDS) - set(TEXT_FIELDS))
        if unknown:
            raise RequestError(f"unknown form field(s) {', '.join(unknown)}", field=unknown[0])
        files: dict[str, tuple[bytes, str]] = {}
        for key in FILE_FIELDS:
            item = form.get(key)
            if item is None:
                continue
            if not isinstance(item, UploadFile):
                raise RequestError("must be a file upload (multipart part with a filename)", field=key)
            data = await item.read()
            label = safe_name(item.filename, f"{key}.csv" if key == "log" else f"{key}.txt")
            _check_rows(data, label, max_rows)
            files[key] = (data, label)
        for key in TEXT_FIELDS:
            if isinstance(form.get(key), UploadFile):
                raise RequestError("must be a text field, not a file", field=key)
        if "log" not in files:
            raise RequestError("a flight log file is required", field="log")

        options: dict = {}
        if form.get("mapping"):
            options["mapping"] = _json_or_text(str(form["mapping"]), "mapping")
        offset = _float(form, "clock_offset_s")
        if offset is not None:
            options["clock_offset_s"] = offset
        orientuv = str(form.get("orientuv") or "std").strip().lower()
        if orientuv not in ORIENTUV:
            raise RequestError(f"expected one of {', '.join(ORIENTUV)}, got {orientuv[:20]!r}", field="orientuv")
        options["orientuv"] = orientuv
        airflow = str(form.get("airflow") or "auto").strip().lower()
        if airflow not in AIRFLOW_CHOICES:
            raise RequestError(f"expected one of {', '.join(AIRFLOW_CHOICES)}, got {airflow[:20]!r}", field="airflow")
        if airflow != "auto":  # at its default it is left out, so the stored options read as before
            options["airflow"] = airflow
        utc_offset = _float(form, "utc_offset_h")
        if utc_offset is not None:
            options["utc_offset_h"] = utc_offset  # its range is load_flight's to check (one message)
        if form.get("anemometer_order"):
            order = _json_or_text(str(form["anemometer_order"]), "anemometer_order")
            if isinstance(order, str):
                order = [p.strip() for p in re.split(r"[,\s]+", order) if p.strip()]
            if not isinstance(order, list) or not all(isinstance(p, str) for p in order):
                raise RequestError("expected a list of field tags such as S,D,U,V,W,T", field="anemometer_order")
            options["anemometer_order"] = order
        rate = _float(form, "anemometer_rate_hz")
        if rate is not None:
            if rate <= 0:
                raise RequestError("must be > 0 Hz", field="anemometer_rate_hz")
            options["anemometer_rate_hz"] = rate
        if form.get("anemometer_start_utc"):
            # validated here (422 naming the field), kept as text so the options stay JSON
            options["anemometer_start_utc"] = parse_start_utc(str(form["anemometer_start_utc"])).isoformat()
        strip = str(form.get("strip_location") or "").strip().lower()
        if strip not in _TRUE + _FALSE:
            raise RequestError(f"expected true or false, got {strip[:20]!r}", field="strip_location")
        req = None
        if form.get("request") not in (None, ""):
            req = _json_or_text(str(form["request"]), "request")
            if not isinstance(req, dict):
                raise RequestError("expected a JSON object (the rescue request)", field="request")
        name = str(form.get("name") or "").strip() or None
        if name is not None and len(name) > MAX_NAME_CHARS:  # the schema's maxLength: said, not cut
            raise RequestError(f"{len(name)} characters; at most {MAX_NAME_CHARS}", field="name")
        if files.get("anemometer") is None and (
            "anemometer_order" in options or "anemometer_rate_hz" in options or "anemometer_start_utc" in options
        ):
            raise RequestError("given without an anemometer file", field="anemometer")
        log, log_name = files["log"]
        anemometer, anemometer_name = files.get("anemometer", (None, None))
        return UploadForm(
            log=log,
            log_name=log_name,
            anemometer=anemometer,
            anemometer_name=anemometer_name,
            name=name,
            strip_location=strip in _TRUE,
            request=req,
            options=options,
        )
    finally:
        await form.close()


def load_upload(form: UploadForm):
    """``homewind.service.flights.load_flight`` on an upload (CPU-bound: run it on the pool)."""
    return load_flight(
        form.log,
        form.log_name,
        anemometer=form.anemometer,
        anemometer_name=form.anemometer_name,
        **form.options,
    )
