"""What the app answers outside its routes, kept to the API's contract: a 405 names in Allow the methods the path
really has (FastAPI's names only those of the first route that matched the path, the page's mount none), and
every HTTP error is JSON with the error model."""

from __future__ import annotations

import re
from functools import lru_cache

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse
from fastapi.routing import iter_route_contexts
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import compile_path

MAX_BODY_BYTES = 1 << 20  # the API's largest body (a round's settings) is a few KB; the websocket has its own


def allowed_methods(app: FastAPI, path: str) -> list[str]:
    """The methods some route of `app` answers on `path` (the page's mount at / is no route of the API)."""
    methods: set[str] = set()
    for route in iter_route_contexts(app.routes):
        route_methods = getattr(route, "methods", None)
        if route_methods and route.path and _path_regex(route.path).match(path):
            methods |= set(route_methods)
    if "GET" in methods:
        methods.add("HEAD")
    return sorted(methods)


@lru_cache(maxsize=512)
def _path_regex(path: str) -> re.Pattern[str]:
    return compile_path(path)[0]


async def _http_error(request: Request, error: Exception) -> JSONResponse:
    assert isinstance(error, StarletteHTTPException)
    headers = dict(error.headers or {})
    if error.status_code == 405:
        allow = allowed_methods(request.app, request.url.path) or ["GET", "HEAD"]  # the page: GET only
        headers["Allow"] = ", ".join(allow)
    return JSONResponse({"detail": error.detail}, status_code=error.status_code, headers=headers)


def keep_contract(app: FastAPI) -> None:
    """405s with Allow; bodies are limited by FastAPI itself (`FastAPI(max_body_size=MAX_BODY_BYTES)`, app.py)."""
    app.add_exception_handler(StarletteHTTPException, _http_error)
