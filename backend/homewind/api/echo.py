"""A client's text in our messages, cut short: ids, paths and names echoed back, never megabytes.

Kept out of :mod:`homewind.api.errors` (which imports FastAPI) so that the access log and the
storage, and through them the command line, can use it without importing the web stack.
"""

from __future__ import annotations

# A client's text echoed in a message (a flight id, a path, a name from a bundle) is cut to this many
# characters: ids are 12 hex digits, and a 10 MB id must not come back as a 10 MB error body.
ECHO_CHARS = 64
# The longest message a response carries (a backstop for any other echo; ours are a few hundred).
MAX_MESSAGE_CHARS = 2000


PATH_ECHO_CHARS = 200  # a URL path echoed in a 404 / 405 message


def echo(text: object, limit: int = ECHO_CHARS, quote: bool = True) -> str:
    """A client's text for a message (``repr`` unless ``quote`` is False), cut to ``limit`` characters
    with "…" and its length when longer."""
    text = str(text)
    shown = text if len(text) <= limit else text[:limit]
    shown = repr(shown) if quote else shown
    return shown if len(text) <= limit else f"{shown}… ({len(text)} characters)"
