"""The dashboard's HTML as the server renders it (the browser test drives it for real):
job list and filters, a job page with every section, fragments, errors."""

from __future__ import annotations

import re

from tests.dashboard.conftest import Finished
from tests.service.test_api import job_body


def test_job_list_shows_jobs_and_filters_them(finished: Finished) -> None:
    api, done = finished.api, finished.pddl
    queued = api.post("/api/v1/jobs", json=job_body(seed=3)).json()["id"]
    try:
        page = api.get("/")
        assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
        assert done[:8] in page.text and queued[:8] in page.text
        assert finished.pictured[:8] in page.text
        assert 'id="submit-job"' in page.text and 'type="file"' in page.text
        only_queued = api.get("/", params={"status": "queued"}).text
        assert queued[:8] in only_queued and done[:8] not in only_queued
        pictured = api.get("/", params={"env": "pictured-pddl"}).text
        assert finished.pictured[:8] in pictured and done[:8] not in pictured
        none = api.get("/", params={"env": "pictured-pddl", "status": "failed"}).text
        assert "no jobs match these filters" in none
        rows = api.get("/", params={"fragment": "true"}).text
        assert rows.lstrip().startswith("<table") and 'data-active="true"' in rows
    finally:
        api.post(f"/api/v1/jobs/{queued}/cancel")
        finished.dispatcher.sent.clear()


def test_a_bad_filter_is_named(finished: Finished) -> None:
    page = finished.api.get("/", params={"status": "sleeping"})
    assert page.status_code == 422
    assert "status: one of queued, running" in page.text and "sleeping" in page.text


def test_job_page_has_every_section(finished: Finished) -> None:
    job_id = finished.pddl
    html = finished.api.get(f"/jobs/{job_id}").text
    assert "succeeded" in html and job_id in html
    for plot in ("plot-f1", "plot-nes", "plot-uncertain"):
        assert re.search(rf'<svg class="plot" id="{plot}"[^>]*>.*?<polyline class="line"', html)
    assert html.count('class="action-tree"') == 4  # blocksworld's four actions
    assert "(handempty)" in html and 'class="bar"' in html
    assert 'download="domain.pddl"' in html and 'download="plan.txt"' in html
    assert 'id="domain-diff"' in html and "+++ domain v" in html
    assert html.count('class="iteration"') >= 2
    assert "no observation images (this environment renders none)" in html
    assert "predicted error" in html and "planner" in html
    assert 'data-active="false"' in html  # finished: the script stops refreshing
    assert '<dd id="job-task">BLOCKS / BLOCKS-4-1</dd>' in html
    assert "max iterations 100" in html and "no ablation" in html


def test_job_list_and_page_name_the_task_and_ablations(finished: Finished) -> None:
    job_id = finished.run(ablations={"prospection": False, "error_prediction": True})
    html = finished.api.get(f"/jobs/{job_id}").text
    assert "; without prospection</p>" in html
    listing = finished.api.get("/").text
    row = next(r for r in listing.split("<tr") if job_id[:8] in r)
    assert "<td>BLOCKS / BLOCKS-4-1</td>" in row


def test_belief_changes_and_chosen_diff(finished: Finished) -> None:
    job_id = finished.pddl
    first = finished.api.get(f"/jobs/{job_id}/body", params={"belief": 1}).text
    assert "changes since iteration 0" in first and 'class="new"' in first
    diff = finished.api.get(f"/jobs/{job_id}/body", params={"from": 1, "to": 2}).text
    assert "--- domain v1" in diff and "+++ domain v2" in diff
    assert "<html" not in diff  # a fragment, not a page


def test_images_of_an_environment_that_renders_them(finished: Finished) -> None:
    html = finished.api.get(f"/jobs/{finished.pictured}").text
    sources = re.findall(r'<img src="([^"]+)" alt="observation"', html)
    assert sources, "the image area shows the observations"
    assert "this environment renders none" not in html
    image = finished.api.get(sources[0])
    assert image.status_code == 200 and image.content.startswith(b"\x89PNG")


def test_unknown_job_page_is_a_404_page(finished: Finished) -> None:
    page = finished.api.get("/jobs/does-not-exist")
    assert page.status_code == 404 and "job does-not-exist not found" in page.text


def test_static_script_and_style_are_served(finished: Finished) -> None:
    script = finished.api.get("/static/dashboard.js")
    assert script.status_code == 200 and "api/v1/jobs" in script.text
    assert finished.api.get("/static/dashboard.css").status_code == 200
    page = finished.api.get("/").text
    assert not re.search(r'(src|href)="(https?:)?//', page), "nothing loaded from elsewhere"
