"""The report's index.html in a real browser: headless Chromium driven by selenium.

Checks: every image has loaded (naturalWidth > 0), the page made no network request, no element
is wider than a 1024-px viewport, and the headline numbers in the DOM equal report.json.

Needs Debian's ``chromium`` and ``chromium-driver`` (``make test`` installs them when it can, as
root with apt-get). Without them the test is SKIPPED, saying so in pytest's summary (``-rs``).
"""

import json
import re
import shutil
from pathlib import Path

import pytest
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
VIEWPORT = 1024


def _browser_or_skip():
    try:
        import selenium  # noqa: F401
    except ImportError:
        pytest.skip("report browser test NOT RUN: selenium is not installed (pip install -e '.[dev]')")
    if not CHROMIUM or not DRIVER:
        pytest.skip("report browser test NOT RUN: headless Chromium is not installed (apt-get install chromium "
                    "chromium-driver; `make test` does it when run as root with apt-get)")


@pytest.fixture(scope="module")
def browser():
    _browser_or_skip()


@pytest.fixture(scope="module")
def page(browser, tmp_path_factory, full_report):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    out = full_report[0]
    base = tmp_path_factory.mktemp("browser")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--disable-dev-shm-usage", f"--user-data-dir={base / 'profile'}", f"--window-size={VIEWPORT},800"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    try:
        driver = webdriver.Chrome(service=Service(executable_path=DRIVER), options=opts)
    except Exception as exc:  # noqa: BLE001 - a browser that will not start is a skip, said out loud
        pytest.skip(f"report browser test NOT RUN: headless Chromium would not start ({type(exc).__name__}: "
                    f"{str(exc).splitlines()[0] if str(exc) else ''})")
    try:
        driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                               {"width": VIEWPORT, "height": 800, "deviceScaleFactor": 1, "mobile": False})
        before = driver.get_log("performance")  # the browser's own start-up pages (chrome://), drained
        driver.get((out / "index.html").as_uri())
        driver.execute_script("return document.readyState")
        yield driver, json.loads((out / "report.json").read_text()), before
    finally:
        driver.quit()


def test_every_image_loaded(page):
    driver, doc, _ = page
    images = driver.execute_script(
        "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.src.slice(0, 22)])")
    figures = [f for s in doc["sections"] for f in s["figures"]]
    assert len(images) == len(figures) >= 10
    for complete, width, src in images:
        assert complete and width > 0, src
        assert src == "data:image/png;base64,"


def test_no_network_request(page):
    driver, _, before = page

    def requested(log):
        return [json.loads(e["message"])["message"]["params"]["request"]["url"] for e in log
                if json.loads(e["message"])["message"].get("method") == "Network.requestWillBeSent"]
    urls = requested(driver.get_log("performance"))
    assert any(u.endswith("index.html") for u in urls), "the log did not see the page itself: the check is blind"
    assert [u for u in urls if not u.startswith(("file:", "data:"))] == []
    # nothing reached for the network at any time, start-up included
    assert [u for u in requested(before) + urls if re.match(r"(https?|wss?|ftp):", u)] == []
    resources = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert [u for u in resources if not u.startswith(("file:", "data:"))] == []


def test_nothing_wider_than_the_viewport(page):
    driver, _, _ = page
    width = driver.execute_script("return window.innerWidth")
    assert width == VIEWPORT
    wide = driver.execute_script("""
        const w = window.innerWidth, out = [];
        for (const el of document.querySelectorAll('body *')) {
            const r = el.getBoundingClientRect();
            if (r.width > 0 && (r.right > w + 0.5 || r.left < -0.5))
                out.push(el.tagName + ' ' + (el.className || '') + ' ' + Math.round(r.left) + '..' + Math.round(r.right));
        }
        return out;""")
    assert wide == []
    assert driver.execute_script("return document.documentElement.scrollWidth") <= VIEWPORT


def test_headline_numbers_in_the_dom_equal_report_json(page):
    from selenium.webdriver.common.by import By
    driver, doc, _ = page
    shown = {el.get_attribute("data-key"): (el.text, el.get_attribute("data-value"))
             for el in driver.find_elements(By.CSS_SELECTOR, "#key-figures [data-key]")}
    numbers = doc["numbers"]["headline"]
    want = {c["key"]: c for card in doc["headline"] for c in card["cells"] if c.get("key")}
    assert {"torque_Nm", "torque_ozin", "breakaway_deg", "margin_min", "stress_MPa",
            "pair_axial_stiffness_N_per_um", "gapping_load_N"} <= set(shown)
    assert set(shown) == set(want)
    for key, (text, value) in shown.items():
        assert text == want[key]["t"], key
        if want[key]["v"] is None:
            continue
        assert float(value) == numbers[key] == want[key]["v"], key
        m = re.search(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?", text)
        digits = len((m.group(1) or ".")[1:])
        assert abs(float(m.group(0)) - numbers[key]) <= 0.5 * 10.0 ** (-digits) * 10.0 ** int(
            (m.group(2) or "e0")[1:]) * (1 + 1e-9), key
