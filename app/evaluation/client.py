"""The REST API as the evaluation sees it: submit, read, wait. httpx only."""

from __future__ import annotations

from typing import Any

import httpx

TERMINAL = frozenset({"succeeded", "exhausted", "failed", "cancelled"})


class ApiError(Exception):
    """The API refused a request (``status``) or could not be reached (``status`` None); the
    message says which and why."""

    def __init__(self, message: str, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


class ApiClient:
    def __init__(self, base: str, timeout_s: float = 30.0) -> None:
        self.base = base.rstrip("/")
        self.http = httpx.Client(base_url=self.base, timeout=timeout_s)

    def close(self) -> None:
        self.http.close()

    def check(self) -> None:
        """Raise ApiError unless the service answers its health check."""
        self._call("GET", "/healthz")

    def submit(self, request: dict[str, Any]) -> dict[str, Any]:
        return self._call("POST", "/api/v1/jobs", json=request)

    def job(self, job_id: str) -> dict[str, Any] | None:
        """The job, or None when the service does not know it (another database)."""
        try:
            return self._call("GET", f"/api/v1/jobs/{job_id}")
        except ApiError as exc:
            if exc.status == 404:
                return None
            raise

    def _call(self, method: str, path: str, **kwargs: Any) -> dict[str, Any]:
        try:
            response = self.http.request(method, path, **kwargs)
        except httpx.HTTPError as exc:
            raise ApiError(f"{method} {self.base}{path}: {type(exc).__name__}: {exc}") from None
        if response.status_code >= 400:
            raise ApiError(
                f"{method} {path}: {response.status_code} {describe(response)}",
                response.status_code,
            )
        body: dict[str, Any] = response.json()
        return body


def describe(response: httpx.Response) -> str:
    """The API's own error text: FastAPI's ``detail`` (a string, or a list naming fields)."""
    try:
        detail = response.json().get("detail", response.text)
    except ValueError:
        return response.text[:500]
    if isinstance(detail, list):
        return "; ".join(
            f"{'.'.join(str(p) for p in item.get('loc', []))}: {item.get('msg', '')}"
            for item in detail
        )
    return str(detail)
