"""The console's HTTP routes: the page, what it polls, and its presses (FastAPI).

Every press is ``POST /api/<action>`` with the page's session in ``X-Session``; a refused one
answers 400 or 403 with ``{"error": "<one line>"}``. The presses run in the server's thread pool,
never on its event loop, so a long pre-flight holds up no E-STOP. Requests name this machine
(``Host``; a POST's ``Origin`` too), which keeps other web sites' pages out. With an access token
(``--listen``), every request needs it: the ``?token=`` of the printed URL, kept in a cookie.
"""

from __future__ import annotations

import hmac
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from fastapi import FastAPI, Request
from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response
from starlette.concurrency import run_in_threadpool

from vbench_cli.console_request import InputError, request_from
from vbench_cli.station_control import Station
from vbench_core.errors import VbenchError

COOKIE = "vbench_console_token"
PLAIN = ("stop", "claim", "release")
"""Presses without a body."""
WITH_BODY = ("check", "start", "reset")
"""Presses with a JSON body: the choice, or the acknowledged reason."""


LOCAL_HOSTS = ("localhost", "127.0.0.1", "::1")


def make_app(station: Station, page: Path, token: str | None) -> FastAPI:
    """The app over one station: served on localhost (no token), requests must name it;
    served elsewhere, they must carry the token."""
    app = FastAPI(docs_url=None, redoc_url=None, openapi_url=None)
    if token is not None:
        app.middleware("http")(_token_check(token))
    else:
        app.middleware("http")(_host_check(LOCAL_HOSTS))

    @app.get("/")
    def index() -> HTMLResponse:
        return HTMLResponse(page.read_text(), headers={"Cache-Control": "no-store"})

    @app.post("/api/session")
    def session() -> dict[str, Any]:
        return station.join()

    @app.get("/api/view")
    def view(request: Request) -> Any:
        return _do(lambda: station.view(request.headers.get("x-session", "")))

    @app.post("/api/estop")
    def estop(request: Request) -> Any:  # its own route: no body, no session needed
        return _do(lambda: station.estop(request.headers.get("x-session", "")))

    @app.post("/api/{action}")
    async def act(action: str, request: Request) -> Any:
        if action not in PLAIN + WITH_BODY:
            return JSONResponse({"error": f"no action {action!r}"}, 404)
        body = None
        if action in WITH_BODY:
            try:
                body = await request.json()
            except ValueError:
                return JSONResponse({"error": "the request is not JSON"}, 400)
        sid = request.headers.get("x-session", "")
        return await run_in_threadpool(_do, lambda: _press(station, action, sid, body))

    @app.get("/files/{path:path}")
    def files(path: str) -> Any:
        target = (station.out / path).resolve()
        if not target.is_relative_to(station.out) or not target.is_file():
            return JSONResponse({"error": "no such file"}, 404)
        return FileResponse(target)

    return app


def _host_check(hosts: tuple[str, ...]) -> Any:
    """The middleware that refuses a request naming another host (DNS rebinding), or a POST
    from another site's page (its ``Origin``)."""

    async def need_host(request: Request, call_next: Any) -> Response:
        host = urlsplit(f"//{request.headers.get('host', '')}").hostname or ""
        origin = request.headers.get("origin")
        if host not in hosts or (
            request.method == "POST" and origin and urlsplit(origin).hostname not in hosts
        ):
            return JSONResponse({"error": "this console answers its own pages only"}, 403)
        return await call_next(request)

    return need_host


def _token_check(token: str) -> Any:
    """The middleware that asks every request for the access token (query, then cookie)."""

    async def need_token(request: Request, call_next: Any) -> Response:
        given = request.query_params.get("token") or request.cookies.get(COOKIE) or ""
        if not hmac.compare_digest(given.encode(), token.encode()):
            return JSONResponse({"error": "this console needs its access token"}, 401)
        response = await call_next(request)
        if request.query_params.get("token"):
            response.set_cookie(COOKIE, token, httponly=True, samesite="strict")
        return response

    return need_token


def _press(station: Station, action: str, sid: str, body: Any) -> Any:
    """One press: its body (the choice, or the acknowledged reason) checked first."""
    if action in PLAIN:
        return getattr(station, action)(sid)
    if action == "reset":
        ack = body.get("acknowledged", "") if isinstance(body, dict) else ""
        return station.reset(sid, str(ack))
    return getattr(station, action)(sid, request_from(body))


def _do(fn: Any) -> Any:
    """Run a press; a refusal is one line for the page."""
    try:
        out = fn()
    except InputError as exc:
        status = 403 if str(exc).startswith(("view-only", "unknown console session")) else 400
        return JSONResponse({"error": str(exc)}, status)
    except VbenchError as exc:
        return JSONResponse({"error": str(exc)}, 400)
    except Exception as exc:  # a fault of ours: still one line on the page, never a traceback
        return JSONResponse({"error": f"console fault: {type(exc).__name__}: {exc}"}, 500)
    return {"ok": True} if out is None else out
