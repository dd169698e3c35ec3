"""The dashboard in headless Chromium (Debian's, driven by playwright) against a real
``psalmv serve``: job list, a job page whose belief trees, plots and observation images
render, live progress, cancel and resume, a domain download, and errors as the API states
them. Screenshots go to the test's tmp_path. Without a browser the test is skipped
outside CI and fails under CI=true (.ci/run installs Chromium)."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from app.pddl.parser import parse_domain
from tests.live_service import live_service, wait_for
from tests.service.test_api import job_body

ARGS = [
    "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]  # fmt: skip


def chromium() -> str:
    """Debian's Chromium, or the reason the test cannot run."""
    path = os.environ.get("PSALMV_TEST_CHROMIUM") or shutil.which("chromium") or ""
    problem = ""
    if not path or not Path(path).exists():
        problem = "Chromium not installed (apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        problem = "playwright not installed (pip install -e '.[test]')"
    if problem:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(problem + " (under CI .ci/run installs it)")
        pytest.skip(problem)
    return path


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    path = chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as driver:
        instance = driver.chromium.launch(executable_path=path, args=ARGS)
        yield instance
        instance.close()


@pytest.fixture(scope="module")
def service(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    plugins = "tests.dashboard.image_env,tests.service.slow_env"
    with live_service(tmp_path_factory.mktemp("browser-service"), plugins) as base:
        yield base


def submit(base: str, env: str = "pddl", **options: object) -> str:
    body = job_body()
    body["env"] = {"name": env, "options": {**body["env"]["options"], **options}}  # type: ignore[index]
    response = httpx.post(f"{base}/api/v1/jobs", json=body, timeout=30)
    assert response.status_code == 201, response.text
    return str(response.json()["id"])


@pytest.fixture
def page(browser: Any) -> Iterator[Any]:
    context = browser.new_context(viewport={"width": 1280, "height": 900}, accept_downloads=True)
    tab = context.new_page()
    errors: list[str] = []
    tab.on("pageerror", lambda exc: errors.append(str(exc)))
    yield tab
    context.close()
    assert not errors, f"script errors on the page: {errors}"


def test_job_page_renders_trees_plots_images_and_downloads(
    service: str, page: Any, tmp_path: Path
) -> None:
    job_id = submit(service, "pictured-pddl")
    assert wait_for(service, job_id)["status"] == "succeeded"
    page.goto(f"{service}/jobs/{job_id}")

    assert page.locator("#job-status").inner_text() == "succeeded"
    trees = page.locator(".action-tree")
    assert trees.count() == 4
    pick_up = page.locator('.action-tree[data-action="pick-up"]')
    assert pick_up.locator("li.statement").count() >= 5
    bar = pick_up.locator(".bar > span").first
    assert bar.bounding_box()["width"] > 10, "a belief bar is drawn"

    for plot in ("#plot-f1", "#plot-nes", "#plot-uncertain"):
        box = page.locator(plot).bounding_box()
        assert box and box["width"] > 100 and box["height"] > 50
        assert page.locator(f"{plot} circle").count() >= 2
    points = page.locator("#plot-f1 polyline.line").get_attribute("points")
    assert len(points.split()) >= 2

    images = page.locator(".iteration[open] .images img")
    assert images.count() >= 1
    images.first.scroll_into_view_if_needed()
    page.wait_for_function(
        "() => Array.from(document.querySelectorAll('.iteration[open] .images img'))"
        ".every(img => img.complete && img.naturalWidth > 0)"
    )

    with page.expect_download() as download_info:
        page.locator("#download-domain").click()
    download = download_info.value
    assert download.suggested_filename == "domain.pddl"
    saved = tmp_path / "domain.pddl"
    download.save_as(saved)
    text = saved.read_text()
    assert text == httpx.get(f"{service}/api/v1/jobs/{job_id}/domain", timeout=10).text
    assert {a.name for a in parse_domain(text).actions} == {
        "pick-up", "put-down", "stack", "unstack",
    }  # fmt: skip

    page.locator("select[name=from]").select_option("1")
    page.locator("#domain form button").click()
    page.wait_for_function(
        "() => document.querySelector('#domain-diff').textContent.includes('--- domain v1')"
    )

    page.screenshot(path=str(tmp_path / "job.png"), full_page=True)
    page.goto(f"{service}/")
    assert page.locator(f'a[href="/jobs/{job_id}"]').count() == 1
    page.screenshot(path=str(tmp_path / "jobs.png"), full_page=True)
    print(f"screenshots: {tmp_path / 'job.png'}, {tmp_path / 'jobs.png'}")


@pytest.fixture(scope="module")
def finished_pddl(service: str) -> str:
    job_id = submit(service)
    assert wait_for(service, job_id)["status"] == "succeeded"
    return job_id


def test_image_area_without_images(service: str, finished_pddl: str, page: Any) -> None:
    job_id = finished_pddl
    page.goto(f"{service}/jobs/{job_id}")
    area = page.locator(".iteration[open] .images")
    assert area.locator("img").count() == 0
    assert "renders none" in area.inner_text()


def test_live_progress_cancel_and_resume(service: str, page: Any) -> None:
    job_id = submit(service, "slow-pddl", delay_s=0.3)
    page.goto(f"{service}/jobs/{job_id}")
    status = page.locator("#job-status")
    page.wait_for_function(
        "() => document.querySelector('#job-status').textContent === 'running'", timeout=60_000
    )
    start = int(page.locator("#job-iteration").inner_text())
    page.wait_for_function(
        f"() => Number(document.querySelector('#job-iteration').textContent) > {start}",
        timeout=60_000,
    )  # the page refreshed itself

    page.get_by_role("button", name="cancel").click()
    page.wait_for_function(
        "() => document.querySelector('#job-status').textContent === 'cancelled'"
    )
    assert page.get_by_role("button", name="cancel").is_disabled()

    page.get_by_role("button", name="resume").click()
    page.wait_for_function(
        "() => ['running', 'queued'].includes(document.querySelector('#job-status').textContent)"
    )
    assert status.inner_text() in ("running", "queued")
    page.get_by_role("button", name="cancel").click()  # leave nothing running
    page.wait_for_function(
        "() => document.querySelector('#job-status').textContent === 'cancelled'"
    )


def test_conflict_is_shown_as_the_api_states_it(
    service: str, finished_pddl: str, page: Any
) -> None:
    job_id = finished_pddl
    page.goto(f"{service}/jobs/{job_id}")
    # The resume button is disabled for a finished job; send the request the script sends.
    page.evaluate(
        "() => { const b = document.querySelector('button[data-post$=\"/resume\"]');"
        " b.disabled = false; b.click(); }"
    )
    error = page.locator("#action-errors .error")
    error.wait_for()
    assert error.inner_text() == f"job {job_id} is succeeded; there is nothing to resume"


def test_submit_form_shows_the_apis_errors_and_submits(
    service: str, page: Any, tmp_path: Path
) -> None:
    good = job_body()["env"]["options"]  # type: ignore[index]
    domain, problem, broken = (tmp_path / n for n in ("domain.pddl", "p01.pddl", "bad.pddl"))
    domain.write_text(good["domain"])
    problem.write_text(good["problem"])
    broken.write_text("(define (domain broken)\n  (:action a :parameters (?x)\n")
    page.goto(f"{service}/")

    page.get_by_role("button", name="submit").click()
    assert "domain.pddl: choose a file" in page.locator("#submit-errors").inner_text()

    page.set_input_files("input[name=domain_file]", str(broken))
    page.set_input_files("input[name=problem_file]", str(problem))
    page.get_by_role("button", name="submit").click()
    error = page.locator("#submit-errors .error").filter(has_text="line ")
    error.wait_for()
    assert error.inner_text().startswith("body.env.options.domain: line ")

    page.set_input_files("input[name=domain_file]", str(domain))
    page.fill("input[name=max_iterations]", "999999")
    page.get_by_role("button", name="submit").click()
    page.locator("#submit-errors .error").filter(has_text="max_iterations").wait_for()
    assert "body.budget.max_iterations: at most" in page.locator("#submit-errors").inner_text()

    page.fill("input[name=max_iterations]", "40")
    page.uncheck("input[name=prospection]")
    page.fill("input[name=seed]", "7")
    page.get_by_role("button", name="submit").click()
    page.wait_for_url(f"{service}/jobs/*")
    job_id = page.url.rsplit("/", 1)[1]
    job = httpx.get(f"{service}/api/v1/jobs/{job_id}", timeout=10).json()
    assert job["seed"] == 7
    assert "without prospection" in page.locator("#job-settings").inner_text()
    httpx.post(f"{service}/api/v1/jobs/{job_id}/cancel", timeout=10)  # leave nothing running
