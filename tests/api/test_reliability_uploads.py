"""Issue 14 over the wire, against a REAL ``homewind serve``: impossible values and over-wide rows are
refused at upload (400 naming file, line, column) and leave the library as it was; an isolated
glitch is dropped with a warning and the flight then rescues and exports (it answered 500 before).
"""

from __future__ import annotations

import socket

import httpx
import pytest

from tests.api.conftest import sample_file

pytestmark = pytest.mark.slow

FEW_DRAWS = {"preset": "physical", "draws": 3, "methods": ["replay", "triangle", "wpm"]}


def steady_with(rows: dict[int, tuple[str, str]]) -> bytes:
    """The steady sample's log with cells replaced: data row -> (header column, new cell)."""
    lines = sample_file("steady").decode().splitlines(keepends=True)
    header = lines[0].rstrip("\n").split(",")
    for k, (column, value) in rows.items():
        cells = lines[k + 1].rstrip("\n").split(",")
        cells[header.index(column)] = value
        lines[k + 1] = ",".join(cells) + "\n"
    return "".join(lines).encode()


def test_impossible_values_are_refused_or_cleaned_at_upload(serve):
    srv = serve()
    with httpx.Client(base_url=srv.url, timeout=120) as c:
        before = len(c.get("/api/flights").json()["flights"])
        # a run of 1e308 mph speeds: refused at its first line, naming the column
        bad = steady_with({k: (" xSpeed(mph)", "1e308") for k in range(1000, 1010)})
        r = c.post("/api/flights", files={"log": ("overflow.csv", bad)})
        assert r.status_code == 400, r.text
        e = r.json()["error"]
        assert (e["code"], e["file"], e["line"], e["column"]) == ("parse_error", "overflow.csv", 1002, " xSpeed(mph)")
        assert "multirotor" in e["message"] and "4.4704e+307 m/s" in e["message"] and "np.float64" not in e["message"]
        # a 31-year jump in the clock: refused where it happens
        lines = sample_file("steady").decode().splitlines(keepends=True)
        jumped = lines[:1001] + [",".join([str(int(ln.split(",")[0]) + 31 * 365 * 86400 * 1000)] + ln.split(",")[1:])
                                 for ln in lines[1001:]]
        r = c.post("/api/flights", files={"log": ("jump.csv", "".join(jumped).encode())})
        assert r.status_code == 400 and r.json()["error"]["line"] == 1002
        assert "31.0 years" in r.json()["error"]["message"]
        # a row with a million extra cells: refused at its line, in the field where they start
        wide = lines[:500] + [lines[500].rstrip("\n") + ",1" * 1_000_000 + "\n"] + lines[501:]
        r = c.post("/api/flights", files={"log": ("wide.csv", "".join(wide).encode())})
        assert r.status_code == 400, r.text
        assert (r.json()["error"]["line"], r.json()["error"]["column"]) == (501, "22")
        assert len(c.get("/api/flights").json()["flights"]) == before  # nothing half-written
        # an isolated glitch (one 1e308 mph speed, one time of 1e300 ms): dropped with a warning
        glitch = steady_with({800: (" xSpeed(mph)", "1e308"), 1500: ("time(millisecond)", "1e300")})
        r = c.post("/api/flights", files={"log": ("glitch.csv", glitch)})
        assert r.status_code == 201, r.text
        warnings = r.json()["summary"]["flight"]["warnings"]
        assert any(w.startswith("2 row(s) with values no multirotor can reach dropped") and "line 802" in w
                   for w in warnings), warnings
        fid = r.json()["flight"]["id"]
        r = c.post(f"/api/flights/{fid}/rescue", json=FEW_DRAWS)
        assert r.status_code == 200, r.text
        assert {m["method"] for m in r.json()["results"]} >= {"replay", "triangle", "wpm"}
        r = c.post(f"/api/flights/{fid}/export/csv", json=FEW_DRAWS)
        assert r.status_code == 200, r.text


def test_a_path_of_absurd_length_costs_little(serve):
    srv = serve()
    for n in (100_000, 10_000_000):  # uvicorn answers the first, and drops the second unread
        s = socket.create_connection(("127.0.0.1", srv.port), timeout=30)
        reply = b""
        try:
            s.sendall(f"GET /api/flights/{'a' * n} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
            while chunk := s.recv(65536):
                reply += chunk
        except OSError:  # the server closed the connection while we were still sending
            pass
        finally:
            s.close()
        assert len(reply) < 2000, reply[:200]
        if reply:
            assert reply.startswith((b"HTTP/1.1 404", b"HTTP/1.1 400", b"HTTP/1.1 414", b"HTTP/1.1 431")), reply[:200]
    assert httpx.get(srv.url + "/api/health", timeout=10).status_code == 200  # and it still serves
