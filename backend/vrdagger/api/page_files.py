"""The built page (frontend/dist) at `/`, as a single-page app: the page's own routes (`/review/<round>`,
`/dashboard`, ...) get index.html, whose router shows the view; the API's paths keep their 404s."""

from __future__ import annotations

from starlette.exceptions import HTTPException
from starlette.responses import Response
from starlette.staticfiles import StaticFiles
from starlette.types import Scope

NOT_PAGE_PREFIXES = ("api/", "ws/", "assets/")  # an unknown API path or a missing asset stays a 404


class PageFiles(StaticFiles):
    async def get_response(self, path: str, scope: Scope) -> Response:
        try:
            return await super().get_response(path, scope)
        except HTTPException as error:
            if error.status_code != 404 or path.startswith(NOT_PAGE_PREFIXES) or "." in path.rsplit("/", 1)[-1]:
                raise
            return await super().get_response("index.html", scope)
