"""Open a built site in a real, headless Chromium (Debian's ``chromium`` and ``chromium-driver``,
driven by ``selenium``), for the browser tests and the benchmark.

The flags keep Chromium off the network (it would otherwise stall on a closed one) and in a new,
empty profile; the browser's console is logged so a caller can check that no script failed.
"""
from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

CHROMIUM = ("chromium", "chromium-browser")
DRIVER = "chromedriver"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage")
IN_VIEW = ("Array.from(document.images).filter(i => { const r = i.getBoundingClientRect(); "
           "return r.bottom > 0 && r.top < innerHeight && r.right > 0 && r.left < innerWidth; })")
PENDING = f"return {IN_VIEW}.some(i => !i.complete);"
BROKEN = f"return {IN_VIEW}.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src);"


def missing() -> str | None:
    """Why headless Chromium cannot run here (a line naming what to install), or None."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e \".[dev]\")"
    if not any(shutil.which(name) for name in CHROMIUM) or not shutil.which(DRIVER):
        return "Chromium is not installed (apt-get install chromium chromium-driver)"
    return None


@contextmanager
def chromium(width: int = 1280, height: int = 900) -> Iterator[object]:
    """A selenium WebDriver of a new headless Chromium window ``width`` x ``height``; quits on exit."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    profile = tempfile.mkdtemp(prefix="amodal-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = next(shutil.which(n) for n in CHROMIUM if shutil.which(n))
    for flag in FLAGS + (f"--user-data-dir={profile}", f"--window-size={width},{height}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(shutil.which(DRIVER)), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def url(path: str | Path) -> str:
    """The ``file://`` URL of a local file."""
    return Path(path).resolve().as_uri()


def errors(driver) -> list[str]:
    """Severe console messages (script errors, failed loads) logged since the last call."""
    return [entry["message"] for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]


def wait_ready(driver, timeout: float = 10.0) -> None:
    """Wait until the page's script has drawn it (``body[data-ready]``) and the images in the
    window have loaded or failed (lazy ones further down load only when scrolled to)."""
    from selenium.webdriver.support.ui import WebDriverWait
    WebDriverWait(driver, timeout).until(
        lambda d: d.execute_script("return document.body.dataset.ready === '1'") and not d.execute_script(PENDING))


def broken_images(driver) -> list[str]:
    """The sources of the images in the window that did not load."""
    return driver.execute_script(BROKEN)
