"""Sniff an uploaded flight log: refuse what is not a CSV, find the header, name the dialect.

Everything here looks at the *content*, never the file name (a raw DJI record is
also called ``*.txt``, and users rename CSVs). Steps:

1. empty file, raw DJI binary flight record (:class:`RawFlightRecordError`), other
   binary data, HTML pages -> refused with a message that says what to do;
2. decode the head as UTF-8 (BOM stripped) and fall back to Latin-1, which cannot
   fail (the real Phantom 4 Pro export carries a 0xA0 byte inside a text cell);
3. skip an optional ``sep=,`` line (PhantomHelp / FlightReader), read the header
   with the ``csv`` module (quotes allowed) and split each name into base + unit;
4. dialect from the names (DESIGN §2.1): ``airdata`` (``time(millisecond)``),
   ``litchi`` (``time(millisecond)`` with ``velocityX``), ``dji-log-parser``
   (``CUSTOM.dateTime``), ``flightreader`` (``sep=`` line, ``[local]`` clocks or
   ``OSD.yaw [360]``; also PhantomHelp), ``txtlog2csv`` (``CUSTOM.updateTime`` without zone
   plus ``OSD.flyTime [s]``), ``djiparsetxt`` (``CUSTOM.updateTime`` and ``OSD.flyTime``, both
   without units).

Raw DJI records are recognised here too (:func:`raw_record_version`): versions 13+ are refused
(encrypted), older ones are decoded by :mod:`homewind.ingest.dji_raw`. Video subtitle files
(``.srt``) are refused saying what they are.
"""

from __future__ import annotations

import csv
import re
import struct
from dataclasses import dataclass

from homewind.errors import ParseError, RawFlightRecordError
from homewind.ingest.columns import ColumnName, split_name

# a number written with a decimal comma: "47,123", "-0,5" (a comma-separated file never has one in a cell)
_DECIMAL_COMMA = re.compile(r"^[-+]?\d+,\d+(?:[eE][-+]?\d+)?$")
SEMICOLON_SAMPLE_LINES = 50  # data rows looked at for decimal commas
HEAD_BYTES = 65536  # enough for any header line we have seen (FlightReader: ~7 kB, 227 columns)
EXPORT_HINT = (
    "export a CSV first: upload the record to Airdata (airdata.com), PhantomHelp "
    "(phantomhelp.com/logviewer) or FlightReader, or convert it with dji-log-parser, "
    "then give Homewind that CSV"
)
_TRISONICA = re.compile(rb"(^|[\s,])(S|S2|D|U|V|W|T)[ :]+-?\d+\.\d+", re.M)
_CONTROL = bytes(c for c in range(1, 32) if c not in (9, 10, 13))  # control bytes no text file has
_NUMBER = re.compile(rb"^[-+]?\d+(\.\d*)?$")
# a subtitle cue's timing line, e.g. "00:00:01,000 --> 00:00:02,000" (SubRip; "." also seen)
_SRT_TIMING = re.compile(rb"^\s*\d{1,2}:\d{2}:\d{2}[,.]\d{1,3}\s*-->\s*\d{1,2}:\d{2}:\d{2}[,.]\d{1,3}", re.M)


@dataclass(frozen=True)
class Sniffed:
    """What the sniffer learnt: header position and names, dialect, decoding."""

    header_line: int  # 1-based line of the header as the user sees it
    header_offset: int  # byte offset of the header line in the data
    columns: list[ColumnName]
    dialect: str | None  # None when no DJI dialect matched (mapped CSVs)
    encoding: str  # "utf-8" or "latin-1"
    has_sep_line: bool
    delimiter: str = ","  # ";" for a spreadsheet's semicolon-separated save (semicolon_format)
    decimal: str = "."  # "," when that save writes decimal commas


def decode_text(data: bytes) -> tuple[str, str]:
    """Decode bytes as UTF-8 (BOM stripped), falling back to Latin-1. Returns (text, encoding).

    A cut in the middle of a multi-byte UTF-8 character at the end of a head slice
    is tolerated (we decode a prefix of the file).
    """
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8"), "utf-8"
    except UnicodeDecodeError as exc:
        if exc.start >= len(data) - 3 and exc.reason.startswith("unexpected end"):
            return data[: exc.start].decode("utf-8"), "utf-8"
        return data.decode("latin-1"), "latin-1"


def normalise_encoding(data: bytes) -> bytes:
    """UTF-16 text with a BOM (spreadsheet "Unicode text" saves) -> UTF-8 bytes; anything else as is."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            return data.decode("utf-16").encode("utf-8")
        except UnicodeDecodeError:
            return data
    return data


def raw_record_version(data: bytes) -> int | None:
    """Format version if ``data`` looks like a raw DJI flight record (``DJIFlightRecord_*.txt``).

    The record starts with a little-endian u64 (end of the records area, within
    the file), a u16 (details length) and a u8 format version (1..15 in the wild;
    13 and later are encrypted), and is binary (NUL bytes) from the start. A record cut off
    while it was copied points past its end; it still counts when the rest of its 100-byte
    prefix is the zeros every version writes there (bytes 20-99), which no text file has.
    """
    if len(data) < 100 or b"\x00" not in data[:100]:
        return None
    records_end, details_len, version = struct.unpack_from("<QHB", data, 0)
    if not (1 <= version <= 30 and records_end > 0 and details_len < 65536):
        return None
    if records_end <= len(data) or (version <= 12 and not data[20:100].strip(b"\x00")):
        return int(version)
    return None


def refuse_encrypted(data: bytes, name: str) -> int | None:
    """The format version of a raw DJI record that can be decoded (1-12), None when ``data`` is none.

    Versions 13 and later are AES-encrypted with keys only DJI's servers give out: they are a
    :class:`RawFlightRecordError` naming the version and how to export a CSV.
    """
    version = raw_record_version(data)
    if version is not None and version >= 13:
        raise RawFlightRecordError(
            name, f"this is a raw DJI binary flight record (format version {version}, encrypted: only DJI's "
            f"servers have its keys), not a CSV: {EXPORT_HINT}"
        )
    return version


def refuse_non_csv(data: bytes, name: str) -> None:
    """Raise a clear error for empty files, raw DJI records, subtitles, binary data and HTML pages."""
    if not data[:HEAD_BYTES].strip() and not data.strip():
        raise ParseError(name, "the file is empty; expected a flight-log CSV", line=1)
    version = refuse_encrypted(data, name)
    if version is not None:  # a decodable record reaching a CSV parser (e.g. through a column mapping)
        raise RawFlightRecordError(
            name, f"this is a raw DJI binary flight record (format version {version}), not a CSV: upload it "
            f"without a column mapping and Homewind decodes it, or {EXPORT_HINT}"
        )
    head = data[:HEAD_BYTES]
    refuse_subtitles(head, name, "a flight-log CSV or a raw DJI flight record (DJIFlightRecord_*.txt)")
    if b"\x00" in head:
        raise ParseError(name, "this is a binary file, not a CSV text file; expected a flight-log CSV", line=1)
    control = len(head) - len(head.translate(None, _CONTROL))
    if control > max(8, len(head) // 100):
        raise ParseError(name, "this looks like binary data, not a CSV text file", line=1)
    start = head.lstrip()[:200].lower()
    if start.startswith((b"<!doctype html", b"<html", b"<?xml", b"<head", b"<body")):
        raise ParseError(
            name, "this is an HTML/XML page, not a CSV (save the exported CSV file, not the web page)", line=1
        )


def refuse_subtitles(head: bytes, name: str, expected: str) -> None:
    """A video subtitle file (``.srt``: numbered cues with ``HH:MM:SS,mmm --> HH:MM:SS,mmm`` lines)
    is a :class:`ParseError` saying what it is and what to upload instead (``expected``).

    DJI cameras write one beside each video; its ``D 118.43m`` / ``H 20.3m`` fields look like
    anemometer tags, and pilots pick it up by mistake.
    """
    m = _SRT_TIMING.search(head)
    if m is None:
        return
    line = head.count(b"\n", 0, m.start()) + 1
    raise ParseError(
        name,
        "this is a video subtitle file (.srt, as DJI cameras write beside each video: timing lines with "
        f"'-->'), not a log; its positions are per video frame, without velocities: upload {expected} instead",
        line=line,
    )


def sniff(data: bytes, name: str) -> Sniffed:
    """Find the header of a flight-log CSV and its dialect (None = no DJI dialect matched)."""
    refuse_non_csv(data, name)
    head, encoding = decode_text(data[:HEAD_BYTES])
    # keep the line terminator to count bytes; "\r\n", "\n" and a lone "\r" all end a line
    lines = head.splitlines(keepends=True)
    line_no, offset_chars = 1, 0
    has_sep = False
    # skip blank lines before the header, then an optional "sep=," line
    while lines and not lines[0].strip():
        offset_chars += len(lines.pop(0))
        line_no += 1
    declared = None
    if lines and lines[0].strip().lower().replace('"', "").startswith("sep="):
        sep = lines[0].strip().replace('"', "")[4:]
        if sep not in (",", ";", ""):
            raise ParseError(name, f"separator {sep!r} is not supported; expected sep=, (or sep=; from a "
                             f"spreadsheet)", line=line_no)
        declared = sep or ","
        offset_chars += len(lines.pop(0))
        line_no += 1
        has_sep = True
    if not lines:
        raise ParseError(name, "no header line found; expected a CSV header with column names", line=line_no)
    header_text = lines[0]
    if len(lines) == 1 and len(data) > HEAD_BYTES:
        raise ParseError(name, f"the header line is longer than {HEAD_BYTES} bytes", line=line_no)
    if declared == ";" and ";" not in header_text:
        raise ParseError(name, "the first line says sep=; but the header holds no ';'", line=line_no)
    delimiter, decimal = semicolon_format(header_text, lines[1:SEMICOLON_SAMPLE_LINES + 1], declared)
    cells = next(csv.reader([header_text.rstrip("\r\n")], delimiter=delimiter), [])
    columns = [split_name(c, i) for i, c in enumerate(cells)]
    # byte offset of the header: encode the skipped prefix back with the same codec
    prefix = head[:offset_chars]
    header_offset = len(prefix.encode("utf-8" if encoding == "utf-8" else "latin-1"))
    if data.startswith(b"\xef\xbb\xbf"):
        header_offset += 3
    return Sniffed(line_no, header_offset, columns, detect_dialect(columns, has_sep), encoding, has_sep,
                   delimiter, decimal)


def semicolon_format(header: str, rows: list[str], declared: str | None) -> tuple[str, str]:
    """(delimiter, decimal mark) of a CSV: ``(";", ",")`` or ``(";", ".")`` for a spreadsheet's
    semicolon-separated save, ``(",", ".")`` otherwise.

    A spreadsheet in a locale whose decimal mark is a comma (most of Europe) saves "CSV" with ``;``
    between cells and ``,`` inside numbers, sometimes after a ``sep=;`` line. It is read as such when
    that is unambiguous: the header has ``;`` and no ``,`` (no DJI or research header name holds
    either), or ``sep=;`` says so. The decimal mark is ``,`` when a data cell of the first
    SEMICOLON_SAMPLE_LINES rows is a number with a comma (``47,123``): with ``;`` between cells a
    comma can be nothing else (spreadsheets write no thousands separators in CSV).
    """
    text = header.rstrip("\r\n")
    if declared == "," or (declared is None and (";" not in text or "," in text)):
        return ",", "."
    decimal_comma = any(_DECIMAL_COMMA.match(cell.strip()) for row in rows for cell in row.split(";"))
    return ";", "," if decimal_comma else "."


def detect_dialect(columns: list[ColumnName], has_sep_line: bool = False) -> str | None:
    """Dialect from the header names (DESIGN §2.1), None when it is no DJI export we know."""
    names = {(c.base, c.unit) for c in columns}
    bases = {c.base for c in columns}
    if ("time", "millisecond") in names or ("time", "ms") in names:
        return "litchi" if "velocityx" in bases else "airdata"
    if "custom.datetime" in bases and "osd.flytime" in bases:
        return "dji-log-parser"
    if not any(b.startswith("osd.") for b in bases):
        return None
    if "osd.flytime" not in bases:
        return None
    if has_sep_line or any(c.unit == "local" for c in columns) or ("osd.yaw", "360") in names:
        return "flightreader"
    if ("custom.updatetime", None) in names and ("osd.flytime", "s") in names:
        return "txtlog2csv"
    if ("osd.flytime", "s") in names:
        return "flightreader"
    if ("custom.updatetime", None) in names and ("osd.flytime", None) in names:
        return "djiparsetxt"  # node djiparsetxt: OSD names without units, a wall clock, metric
    return "dji-log-parser"


def not_a_flight_log(data: bytes, name: str, sniffed: Sniffed) -> ParseError:
    """The error for a CSV/text file that is no DJI export we know, with a hint when we can guess."""
    bases = {c.base for c in sniffed.columns}
    head = data[:4096]
    if {"vx", "vy", "um", "vm"} <= bases or {"velocity_x", "orientation_w", "position_x"} <= bases:
        return ParseError(
            name,
            "this looks like a merged research CSV, not a DJI export: give a column mapping "
            "(or one of the presets 'nmt-m600p', 'cmu-m100')",
            line=sniffed.header_line,
        )
    first = head.split(b"\n", 1)[0].split()
    untagged = len(first) >= 4 and b"," not in head.split(b"\n", 1)[0] and all(_NUMBER.match(x) for x in first)
    if untagged or (len(_TRISONICA.findall(head)) >= 3 and len(sniffed.columns) < 4):
        return ParseError(
            name,
            "this looks like a TriSonica anemometer log, not a flight log: upload it as the anemometer file",
            line=sniffed.header_line,
        )
    header = head.split(b"\n", 1)[0]
    if sniffed.delimiter == "," and header.count(b";") >= 2 and len(sniffed.columns) <= header.count(b";"):
        return ParseError(
            name,
            "the file looks semicolon-separated (a spreadsheet's save), but its header also holds commas, so "
            "where its cells end is ambiguous: export it again with commas as the separator",
            line=sniffed.header_line,
        )
    if len(sniffed.columns) <= 1 and b"\t" in head.split(b"\n", 1)[0]:
        return ParseError(name, "the file is tab-separated; expected a comma-separated CSV", line=sniffed.header_line)
    return ParseError(
        name,
        "not a DJI flight-log CSV we know: expected an Airdata (time(millisecond), xSpeed...), "
        "PhantomHelp/FlightReader or TXTlogToCSV (OSD.flyTime [s], OSD.xSpeed ...) or dji-log-parser "
        "(CUSTOM.dateTime, OSD.flyTime, ...) header",
        line=sniffed.header_line,
    )
