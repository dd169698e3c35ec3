"""The history endpoints under /api/v1: metric series, domain diffs and the plan, on SQLite
and Postgres, after a real run of the loop (steps delivered in-process)."""

from __future__ import annotations

import pytest

from tests.dashboard.conftest import Finished
from tests.service.test_api import job_body


def test_metric_series_follow_the_iterations(finished: Finished) -> None:
    api, job_id = finished.api, finished.pddl
    items = api.get(f"/api/v1/jobs/{job_id}/metrics").json()["items"]
    job = api.get(f"/api/v1/jobs/{job_id}").json()
    assert items[0]["iteration"] == 0 and items[0]["nes"] == 0
    iterations = [p["iteration"] for p in items]
    assert iterations == sorted(set(iterations))
    nes = [p["nes"] for p in items]
    assert nes == sorted(nes), "NES only grows"
    assert items[-1]["nes"] == job["metrics"]["nes"]
    assert items[-1]["f1"] == pytest.approx(job["metrics"]["f1"])
    assert all(isinstance(p["uncertain_nodes"], int) for p in items)


def test_domain_diff_between_versions(finished: Finished) -> None:
    api, job_id = finished.api, finished.pddl
    versions = api.get(f"/api/v1/jobs/{job_id}/versions").json()["domain"]
    assert len(versions) >= 2
    last = versions[-1]["version"]
    diff = api.get(f"/api/v1/jobs/{job_id}/domain/diff", params={"from": 1, "to": last})
    assert diff.status_code == 200
    lines = diff.json()["lines"]
    assert lines[0] == "--- domain v1" and lines[1] == f"+++ domain v{last}"
    assert any(line.startswith("+") and ":precondition" in line for line in lines[2:])
    same = api.get(f"/api/v1/jobs/{job_id}/domain/diff", params={"from": 2, "to": 2})
    assert same.json()["lines"] == []


def test_domain_diff_errors_name_what_is_wrong(finished: Finished) -> None:
    api, job_id = finished.api, finished.pddl
    missing = api.get(f"/api/v1/jobs/{job_id}/domain/diff", params={"from": 1, "to": 999})
    assert missing.status_code == 404
    assert "version 999 of the domain" in missing.json()["detail"]
    bad = api.get(f"/api/v1/jobs/{job_id}/domain/diff", params={"from": "x", "to": 1})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "from"]
    absent = api.get(f"/api/v1/jobs/{job_id}/domain/diff", params={"to": 1})
    assert absent.status_code == 422
    assert api.get("/api/v1/jobs/nope/domain/diff?from=1&to=2").status_code == 404


def test_plan_download_is_the_jobs_plan(finished: Finished) -> None:
    api, job_id = finished.api, finished.pddl
    plan = api.get(f"/api/v1/jobs/{job_id}/plan")
    assert plan.status_code == 200 and plan.headers["content-type"].startswith("text/plain")
    job = api.get(f"/api/v1/jobs/{job_id}").json()
    assert plan.text.splitlines() == job["result"]["plan"]


def test_plan_and_metrics_of_a_job_not_started(finished: Finished) -> None:
    api = finished.api
    job = api.post("/api/v1/jobs", json=job_body()).json()  # never delivered
    finished.dispatcher.sent.clear()
    assert api.get(f"/api/v1/jobs/{job['id']}/metrics").json() == {"items": []}
    missing = api.get(f"/api/v1/jobs/{job['id']}/plan")
    assert missing.status_code == 404 and "a plan of job" in missing.json()["detail"]
    assert api.get("/api/v1/jobs/nope/metrics").status_code == 404
