"""Screenshots of the dashboard for the docs: the job list and one job page.

    .venv/bin/python docs/screenshots/take.py http://127.0.0.1:8123 jobs.png
    .venv/bin/python docs/screenshots/take.py http://127.0.0.1:8125/jobs/JOB_ID job.png

Needs Debian's Chromium (/usr/bin/chromium) and playwright (the test extra)."""

from __future__ import annotations

import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
LOADED = ("() => Array.from(document.images).filter(i => i.getBoundingClientRect().height)"
          ".every(i => i.complete && i.naturalWidth > 0)")


def main(url: str, name: str) -> None:
    target = Path(__file__).resolve().parent / name
    with sync_playwright() as driver:
        browser = driver.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        page = browser.new_page(viewport={"width": 1280, "height": 900})
        page.goto(url)
        page.evaluate("() => document.querySelectorAll('img').forEach(i => i.loading = 'eager')")
        page.wait_for_function(LOADED)
        page.screenshot(path=str(target), full_page=True)
        browser.close()
    print(f"wrote {target}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
