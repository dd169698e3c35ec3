"""The FastAPI application: ``create_app()`` for uvicorn, tests and ``psalmv serve``."""

from __future__ import annotations

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles

from app.api.history_routes import history
from app.api.routes import health, router
from app.dashboard.pages import STATIC, pages
from app.plugins import load_plugins
from app.service.dispatch import Dispatcher
from app.settings import Settings, get_settings


def create_app(settings: Settings | None = None, dispatcher: Dispatcher | None = None) -> FastAPI:
    api = FastAPI(
        title="PSALM-V",
        version="0.1.0",
        description="Learn planning actions' preconditions and effects by acting: induction jobs.",
    )
    api.state.settings = settings or get_settings()
    load_plugins(api.state.settings)  # their environments are accepted in job requests
    if dispatcher is None:
        from workers.celery_app import CeleryDispatcher, create_celery

        dispatcher = CeleryDispatcher(create_celery(api.state.settings))
    api.state.dispatcher = dispatcher
    api.include_router(router)
    api.include_router(history)
    api.include_router(pages)
    api.mount("/static", StaticFiles(directory=STATIC), name="static")
    api.include_router(health)
    api.include_router(health, prefix="/api/v1")

    @api.exception_handler(RequestValidationError)
    async def _invalid(_: Request, exc: RequestValidationError) -> JSONResponse:
        detail = [
            {"loc": list(e.get("loc", ())), "msg": e.get("msg", ""), "type": e.get("type", "")}
            for e in exc.errors()
        ]
        return JSONResponse({"detail": detail}, status_code=422)

    @api.exception_handler(Exception)
    async def _unexpected(_: Request, exc: Exception) -> JSONResponse:
        # A bug must not show a traceback to a user; the log has it.
        import logging

        logging.getLogger("app.api").exception("unhandled error")
        return JSONResponse(
            {"detail": f"internal error ({type(exc).__name__}); the server log has details"},
            status_code=500,
        )

    return api
