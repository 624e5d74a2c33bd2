"""Security headers on every response: no MIME sniffing, no framing, a content policy per kind of page.

The dashboard has delete buttons, so no other site may frame it (clickjacking): ``X-Frame-Options:
DENY`` and CSP ``frame-ancestors 'none'`` everywhere. The content policies allow what each page
really loads and nothing else:

* the dashboard (every path but the two below): scripts, styles, data and images from its own
  origin only; ``style-src 'unsafe-inline'`` because Plotly sets inline styles on what it draws;
  ``img-src data: blob:`` for Plotly's exported images. With a base map (``HOMEWIND_TILE_URL``)
  the tile server's origin, and only it, is added to ``img-src`` and ``connect-src`` (MapLibre
  fetches raster tiles, then decodes them as images); unset, nothing leaves the machine;
* ``/docs``: Swagger UI starts from one inline script that fastapi-offline writes;
* the HTML report (``/api/flights/{id}/report``): a self-contained file with plotly.js inlined, so
  inline scripts and styles, and ``default-src 'none'``: it can load nothing and send nothing.

A pure ASGI middleware (headers added at ``http.response.start``): streaming and gzip unaffected.
"""

from __future__ import annotations

import re

_COMMON = (
    (b"x-content-type-options", b"nosniff"),
    (b"x-frame-options", b"DENY"),
    (b"referrer-policy", b"no-referrer"),
)

DASHBOARD_CSP = ("default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
                 "img-src 'self' data: blob:; connect-src 'self'; worker-src 'self' blob:; object-src 'none'; "
                 "base-uri 'none'; form-action 'self'; frame-ancestors 'none'")
DOCS_CSP = ("default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
            "img-src 'self' data:; object-src 'none'; base-uri 'none'; frame-ancestors 'none'")
REPORT_CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data: blob:; "
              "base-uri 'none'; form-action 'none'; frame-ancestors 'none'")
_REPORT_PATH = re.compile(r"^/api/flights/[^/]+/report$")


def dashboard_csp(tile_origin: str | None = None) -> str:
    """The dashboard's policy; with a base map, ``tile_origin`` may serve images and be fetched."""
    if not tile_origin:
        return DASHBOARD_CSP
    if not re.fullmatch(r"https?://[A-Za-z0-9.\-\[\]:]+", tile_origin):  # a header must not be injectable
        raise ValueError(f"not an origin: {tile_origin!r}")
    return (DASHBOARD_CSP.replace("img-src 'self' data: blob:", f"img-src 'self' data: blob: {tile_origin}")
            .replace("connect-src 'self'", f"connect-src 'self' {tile_origin}"))


def policy_kind(path: str) -> str:
    """Which policy the response to ``path`` carries: "docs", "report" or "dashboard"."""
    if path == "/docs" or path.startswith("/docs/"):
        return "docs"
    return "report" if _REPORT_PATH.match(path) else "dashboard"


class SecurityHeaders:
    """ASGI middleware adding the headers above to every HTTP response (set ones are kept)."""

    def __init__(self, app, tile_origin: str | None = None):
        self.app = app
        self.tile_origin = tile_origin
        # the three policies encoded once (a bad origin is refused here, at start-up); each response picks one
        self._policies = {kind: policy.encode() for kind, policy in
                          (("docs", DOCS_CSP), ("report", REPORT_CSP), ("dashboard", dashboard_csp(tile_origin)))}

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        extra = (*_COMMON, (b"content-security-policy", self._policies[policy_kind(scope.get("path", ""))]))

        async def send_with_headers(message):
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                present = {k.lower() for k, _ in headers}
                headers.extend((k, v) for k, v in extra if k not in present)
                message = {**message, "headers": headers}
            await send(message)

        await self.app(scope, receive, send_with_headers)
