"""The built site in a real headless Chromium, opened from the file system: a filter applied, an
image page opened, an instance's parts switched off, every picture loaded, no script error.

Skipped (with the reason) where Chromium or selenium is missing; ``.ci/run`` installs Chromium
where it can. Screenshots go to ``$AMODAL_SCREENSHOTS`` when set, else to a temporary folder.
"""
import contextlib
import os
from pathlib import Path

import pytest
from browse_fixtures import make_inputs
from datagen_fixtures import cache_dir  # noqa: F401

import manifests
from amodal.browse import SiteConfig, build_site, headless

pytestmark = pytest.mark.skipif(headless.missing() is not None, reason=str(headless.missing()))


@pytest.fixture(scope="module")
def site(tmp_path_factory, cache_dir):  # noqa: F811
    inputs = make_inputs(tmp_path_factory.mktemp("chromium"), cache_dir)
    out = inputs.dataset.parent / "site"
    build_site(SiteConfig(inputs.dataset, out, eval_report=inputs.report, grasp_report=inputs.grasp,
                          show_progress=False))
    return out, manifests.load(inputs.dataset)


@pytest.fixture(scope="module")
def browser():
    from selenium.common.exceptions import WebDriverException
    with contextlib.ExitStack() as stack:
        try:
            driver = stack.enter_context(headless.chromium())
        except WebDriverException as exc:
            pytest.skip(f"headless Chromium does not start here: {exc.msg}")
        yield driver


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> Path:
    folder = Path(os.environ.get("AMODAL_SCREENSHOTS") or tmp_path_factory.mktemp("screenshots"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def opened(browser, path: Path) -> None:
    """Open ``path``, wait for its script and pictures, and check that nothing failed."""
    headless.errors(browser)
    browser.get(headless.url(path))
    headless.wait_ready(browser)
    assert headless.broken_images(browser) == []
    assert headless.errors(browser) == []


def shown_keys(browser) -> list[str]:
    return [card.get_attribute("href").rsplit("/", 1)[1][:-len(".html")]
            for card in browser.find_elements("css selector", "#grid .card")]


def test_index_filter_then_image_page_then_toggle(site, browser, shots):
    from selenium.webdriver.support.ui import Select
    out, ds = site
    opened(browser, out / "index.html")
    assert shown_keys(browser) == ds.keys
    assert len(browser.find_elements("css selector", "#grid img")) == len(ds)
    browser.save_screenshot(str(shots / "index.png"))
    val = ds.manifest["splits"]["val"]
    Select(browser.find_element("id", "filter-split")).select_by_value("val")
    assert shown_keys(browser) == val
    assert "split=val" in browser.current_url
    Select(browser.find_element("id", "filter-sort")).select_by_value("hidden")
    rates = [float(ds.instances(ds.keys.index(k))["occluded_rate"].max()) for k in shown_keys(browser)]
    assert rates == sorted(rates, reverse=True)
    assert headless.errors(browser) == []

    browser.find_element("css selector", "#grid .card").click()
    headless.wait_ready(browser)
    assert headless.broken_images(browser) == [] and headless.errors(browser) == []
    key = browser.current_url.rsplit("/", 1)[1][:-len(".html")]
    assert key in val
    assert len(browser.find_elements("css selector", "#views img")) == 4  # colour, depth, truth, prediction
    sample = ds.get(key)
    rows = browser.find_elements("css selector", "#instances tr[id^=instance-]")
    assert len(rows) == len(sample)
    overlay = browser.find_element("id", "overlay")
    before = browser.execute_script("return arguments[0].toDataURL();", overlay)
    for part in ("visible", "hidden"):
        browser.find_element("id", f"part-0-{part}").click()
    assert overlay.get_attribute("data-drawn") == "3"
    after = browser.execute_script("return arguments[0].toDataURL();", overlay)
    assert after != before, "switching an instance's parts off changed nothing"
    browser.find_element("id", "all-amodal").click()
    assert browser.find_element("id", "part-0-amodal").is_selected()
    browser.save_screenshot(str(shots / "image.png"))
    assert headless.errors(browser) == []

    browser.find_element("id", "back").click()
    headless.wait_ready(browser)
    assert shown_keys(browser)[0] == key, "the index came back with its filter and order"
    browser.get(headless.url(out / "index.html") + "#split=train")
    assert shown_keys(browser) == ds.manifest["splits"]["train"], "a new address sets the filters"
    assert browser.find_element("id", "filter-split").get_attribute("value") == "train"
    assert headless.errors(browser) == []


def test_instances_worst_first_link_to_their_image(site, browser, shots):
    out, ds = site
    opened(browser, out / "instances.html")
    rows = browser.find_elements("css selector", "#instances tr")[1:]
    cells = [row.find_elements("css selector", "td") for row in rows]
    assert len(cells) == sum(len(ds.instances(i)) for i in range(len(ds)))
    ious = [float(c[5].text) for c in cells]
    assert ious == sorted(ious)
    browser.save_screenshot(str(shots / "instances.png"))
    key, instance = cells[0][1].text, cells[0][2].text
    cells[0][1].find_element("tag name", "a").click()
    headless.wait_ready(browser)
    assert browser.current_url.endswith(f"{key}.html#instance-{instance}")
    row = browser.find_element("id", f"instance-{instance}")
    assert all(box.is_selected() for box in row.find_elements("css selector", "input")[::2])
    others = browser.find_elements("css selector", f"#instances tr[id^=instance-]:not(#instance-{instance}) input")
    assert not any(box.is_selected() for box in others), "only the chosen instance is shown"
    assert headless.errors(browser) == []
