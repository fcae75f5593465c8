"""Access control of svoc-console: one bearer token per server, checked on every request.

* The token is generated at start (32 random bytes, URL-safe) and printed once as the URL to open, or
  read from ``--token-file`` (refused unless a regular file owned by this user with no group/other
  permission, like the bench key file; at least 32 characters).
* The page is opened as ``/?token=T``: the server answers with an HttpOnly, SameSite=Strict cookie and
  a redirect to ``/`` (the token leaves the address bar and the history). Every later request (assets,
  API, WebSocket) carries the cookie; scripts may send ``Authorization: Bearer T`` instead.
* Requests that change something (POST) and the WebSocket must also come from the console's own
  origin (``Origin`` header equal to the ``Host``), and ``Host`` must be the address the server listens
  on or ``localhost``: a page of another site cannot drive the console through the operator's browser
  (cross-site request forgery, cross-site WebSocket hijacking, DNS rebinding).
Token comparison is constant time (hmac.compare_digest).
"""

import hmac
import os
import secrets
import stat

COOKIE = "svoc_console_token"


class AccessError(Exception):
    pass


def load_token_file(path):
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW)
    except OSError as e:
        raise AccessError(f"--token-file {path}: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise AccessError(f"--token-file {path}: not a regular file")
        if st.st_uid != os.getuid():
            raise AccessError(f"--token-file {path}: owned by uid {st.st_uid}, not by this user ({os.getuid()})")
        if st.st_mode & 0o077:
            raise AccessError(f"--token-file {path}: permissions {stat.S_IMODE(st.st_mode):04o} are too open "
                              "(allowed: 0600 or 0400)")
        text = os.read(fd, 4096).decode("ascii", "replace").strip()
    finally:
        os.close(fd)
    if len(text) < 32 or not all(c.isalnum() or c in "-_" for c in text):
        raise AccessError(f"--token-file {path}: the token must be at least 32 characters of [A-Za-z0-9_-]")
    return text


def new_token():
    return secrets.token_urlsafe(32)


def token_ok(expected, given):
    return isinstance(given, str) and hmac.compare_digest(expected.encode(), given.encode())


def request_token(headers, cookies, query):
    """The token a request carries: Authorization bearer, else the cookie, else ?token= (first load)."""
    auth = headers.get("Authorization", "")
    if auth.startswith("Bearer "):
        return auth[len("Bearer "):].strip()
    if COOKIE in cookies:
        return cookies[COOKIE]
    return query.get("token")


def host_ok(host_header, allowed_hosts):
    return host_header in allowed_hosts


def origin_ok(origin, host_header):
    """Same-origin check for state-changing requests and the WebSocket. A browser always sends Origin on
    these; a missing one (curl, scripts with the bearer token) is allowed."""
    if origin is None:
        return True
    return origin in (f"http://{host_header}", f"https://{host_header}")
