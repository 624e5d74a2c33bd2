"""A tiny XYZ raster tile server on 127.0.0.1 for the base-map tests and the frontend benchmark.

Every ``GET /{z}/{x}/{y}.png`` answers a 256×256 PNG made here (stdlib only: zlib + struct): a pale
green ground with a grid line on two edges and a darker square whose shade depends on the tile, so
a screenshot shows the tiles and their seams. It records every path asked, for the tests to check
that the map's tiles came from here. CORS is open (``Access-Control-Allow-Origin: *``), as a
public tile server's is: MapLibre fetches tiles cross-origin.
"""

from __future__ import annotations

import re
import struct
import threading
import zlib
from functools import lru_cache
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

TILE_PX = 256
_TILE_PATH = re.compile(r"^/(\d+)/(\d+)/(\d+)\.png$")


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


@lru_cache(maxsize=256)
def tile_png(z: int, x: int, y: int) -> bytes:
    """A 256×256 RGB PNG for tile (z, x, y)."""
    shade = 200 + ((x * 7 + y * 13 + z) % 5) * 8
    ground = bytes((226, 236, 214))
    line = bytes((160, 175, 150))
    block = bytes((shade - 40, shade, shade - 60))
    rows = []
    for r in range(TILE_PX):
        if r < 2:
            rows.append(b"\x00" + line * TILE_PX)
            continue
        inner = 96 <= r < 160
        row = line * 2 + (ground * 94 + block * 64 + ground * 96 if inner else ground * (TILE_PX - 2))
        rows.append(b"\x00" + row)
    raw = b"".join(rows)
    header = struct.pack(">IIBBBBB", TILE_PX, TILE_PX, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header) + _chunk(b"IDAT", zlib.compress(raw, 6)) + _chunk(b"IEND", b"")


class TileServer:
    """``with TileServer() as tiles:`` serves on ``tiles.origin``; ``tiles.template`` is the XYZ URL."""

    def __init__(self) -> None:
        self.requests: list[str] = []
        self._lock = threading.Lock()
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self):  # noqa: N802 - http.server's name
                with outer._lock:
                    outer.requests.append(self.path)
                m = _TILE_PATH.match(self.path.split("?", 1)[0])
                if not m:
                    self.send_error(404)
                    return
                body = tile_png(*(int(g) for g in m.groups()))
                self.send_response(200)
                self.send_header("Content-Type", "image/png")
                self.send_header("Content-Length", str(len(body)))
                self.send_header("Access-Control-Allow-Origin", "*")
                self.send_header("Cache-Control", "max-age=3600")
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *args):  # quiet
                pass

        self._httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self._httpd.daemon_threads = True
        self.port = self._httpd.server_address[1]
        self.origin = f"http://127.0.0.1:{self.port}"
        self.template = self.origin + "/{z}/{x}/{y}.png"
        self._thread = threading.Thread(target=self._httpd.serve_forever, name="tile-server", daemon=True)

    def tiles_served(self) -> list[str]:
        with self._lock:
            return [p for p in self.requests if _TILE_PATH.match(p.split("?", 1)[0])]

    def __enter__(self) -> TileServer:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()
