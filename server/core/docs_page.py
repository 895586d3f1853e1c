"""`/docs`: Swagger UI from files installed with the server, under a policy that admits no other script.

FastAPI's own `/docs` loads Swagger UI's script from a CDN, and `/redoc` ReDoc's and Google's
fonts: code from another party running on the origin whose localStorage holds the participants'
tokens, and where a researcher types the admin token. Here both are off, and `/docs` serves the
Swagger UI that the `fastapi-offline` package ships (FastAPI's documented self-hosting recipe,
packaged) from `/docs/assets/`. Its Content-Security-Policy admits scripts from this origin and
the page's one inline script by its hash, so even a changed page could load nothing from elsewhere;
the validator badge, which would fetch from swagger.io, is off.
"""

from __future__ import annotations

import base64
import hashlib
import re

from fastapi import FastAPI
from fastapi.openapi.docs import get_swagger_ui_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

ASSETS = "/docs/assets"
INLINE_SCRIPT = re.compile(r"<script>(.*?)</script>", re.DOTALL)


def policy(html: str) -> str:
    """The page's Content-Security-Policy: its own origin, plus each inline script of `html` by its SHA-256."""
    hashes = " ".join(f"'sha256-{base64.b64encode(hashlib.sha256(s.encode()).digest()).decode()}'"
                      for s in INLINE_SCRIPT.findall(html))
    return "; ".join([
        "default-src 'none'",
        f"script-src 'self' {hashes}",
        "style-src 'self'",
        "img-src 'self' data:",
        "connect-src 'self'",
        "base-uri 'none'",
        "form-action 'none'",
        "frame-ancestors 'none'",
    ])


def add_docs(app: FastAPI) -> None:
    """Mount the assets and the `/docs` page on an app made with `docs_url=None, redoc_url=None`."""
    page = get_swagger_ui_html(
        openapi_url=app.openapi_url, title=f"{app.title} API", oauth2_redirect_url=None,
        swagger_js_url=f"{ASSETS}/swagger-ui-bundle.js", swagger_css_url=f"{ASSETS}/swagger-ui.css",
        swagger_favicon_url=f"{ASSETS}/favicon.png", swagger_ui_parameters={"validatorUrl": None},
    ).body.decode()
    headers = {"Content-Security-Policy": policy(page)}
    app.mount(ASSETS, StaticFiles(packages=[("fastapi_offline", "static")]), name="docs-assets")

    @app.get("/docs", include_in_schema=False)
    async def docs() -> HTMLResponse:
        return HTMLResponse(page, headers=headers)
