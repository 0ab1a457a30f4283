"""report.html rendered the way a reader meets it: in a real browser (headless Chromium).

A small study is made with the CLI (``pmmkit compare`` of the bundled deep and shallow calm
campaigns on the S175 base model with a 10 deg turn, which writes the fit plots, the models,
the IMO check and report.html, plus ``pmmkit simulate s175 --maneuver zigzag`` into the same
directory, then ``pmmkit report``). Chromium renders report.html from a file URL with the
network services switched off; the test checks that every section is rendered, that nothing
is wider than a 1,280 px window (on screen) or an A4 page (print media), that every embedded
image is decoded (naturalWidth > 0, and its size equals the PNG's own header), that a click
enlarges a figure, that the page loaded nothing from outside, that the tables hold what the
files hold, that printing gives a PDF and that the screenshot is not blank.

The browser is driven through chromedriver's W3C WebDriver HTTP interface with the standard
library (urllib), so no Python package beyond the test extra is needed. Without chromium and
chromedriver (Debian packages ``chromium`` and ``chromium-driver``) the test is skipped.
"""

from __future__ import annotations

import base64
import io
import json
import re
import shutil
import socket
import struct
import subprocess
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from pmmkit.cli import main
from pmmkit.datasets import dataset_path

from pmmkit.reporting.report import SECTIONS as REPORT_SECTIONS

pytestmark = pytest.mark.slow  # a study by the CLI and a headless browser

SECTIONS = ("contents",) + REPORT_SECTIONS
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
WINDOW = (1280, 900)
A4_CSS_PX = 794 - 2 * 45  # A4 width at 96 px/inch less the 12 mm margins of the print CSS


def _find_browser():
    browser = next((p for p in map(shutil.which, BROWSERS) if p), None)
    driver = shutil.which("chromedriver")
    if browser is None or driver is None:
        pytest.skip("no headless browser to render report.html: install chromium and "
                    "chromedriver (Debian: apt-get install chromium chromium-driver)")
    return browser, driver


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class WebDriver:
    """A minimal W3C WebDriver client for chromedriver (session, navigate, script, screenshot)."""

    def __init__(self, browser: str, driver: str, profile: Path):
        self.port = _free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.proc = subprocess.Popen([driver, f"--port={self.port}"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.session = None
        deadline = time.monotonic() + 30
        while True:
            try:
                if self._call("GET", "/status").get("ready"):
                    break
            except OSError:
                pass
            if time.monotonic() > deadline or self.proc.poll() is not None:
                self.close()
                raise RuntimeError("chromedriver did not start")
            time.sleep(0.05)
        args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--no-first-run",
                "--disable-dev-shm-usage", f"--user-data-dir={profile}",
                f"--window-size={WINDOW[0]},{WINDOW[1]}"]
        caps = {"capabilities": {"alwaysMatch": {
            "browserName": "chrome", "pageLoadStrategy": "normal",
            "goog:chromeOptions": {"binary": browser, "args": args}}}}
        try:
            self.session = self._call("POST", "/session", caps)["sessionId"]
        except Exception:
            self.close()
            raise

    def _call(self, method: str, path: str, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=120) as resp:
                return json.loads(resp.read())["value"]
        except urllib.error.HTTPError as exc:  # WebDriver errors come as JSON bodies
            raise RuntimeError(f"WebDriver {method} {path}: {exc.read()[:500]!r}") from None

    def get(self, url: str) -> None:
        self._call("POST", f"/session/{self.session}/url", {"url": url})

    def script(self, source: str):
        return self._call("POST", f"/session/{self.session}/execute/sync",
                          {"script": source, "args": []})

    def screenshot(self) -> bytes:
        return base64.b64decode(self._call("GET", f"/session/{self.session}/screenshot"))

    def print_pdf(self) -> bytes:
        """The page printed to PDF (W3C WebDriver "Print Page", A4 portrait)."""
        body = {"orientation": "portrait", "page": {"width": 21.0, "height": 29.7},
                "background": True}
        return base64.b64decode(self._call("POST", f"/session/{self.session}/print", body))

    def cdp(self, cmd: str, params: dict):
        """A Chrome DevTools command through chromedriver."""
        return self._call("POST", f"/session/{self.session}/goog/cdp/execute",
                          {"cmd": cmd, "params": params})

    def resize(self, width: int, height: int) -> None:
        self._call("POST", f"/session/{self.session}/window/rect",
                   {"width": width, "height": height})

    def close(self) -> None:
        if self.session is not None:
            try:
                self._call("DELETE", f"/session/{self.session}")
            except (OSError, RuntimeError):
                pass
            self.session = None
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


# What the page shows, measured by the browser after the load event (all images decoded).
PROBE = """
const sections = {};
for (const id of arguments_ids) {
  const el = document.getElementById(id);
  sections[id] = el === null ? null :
    {tag: el.tagName, text: el.textContent, visible: el.getBoundingClientRect().height > 0};
}
const cell = c => { const dn = c.querySelector('.dn'); return dn ? dn.title : c.textContent; };
const tables = {};
for (const id of arguments_ids) {
  const found = [];
  let el = document.getElementById(id);
  el = el && el.nextElementSibling;
  while (el && el.tagName !== 'H2') {
    const list = el.tagName === 'TABLE' ? [el] : Array.from(el.querySelectorAll('table'));
    for (const t of list) found.push({
      head: Array.from(t.tHead.rows[0].cells).map(c => c.textContent),
      rows: Array.from(t.tBodies[0].rows).map(r => Array.from(r.cells).map(cell))});
    el = el.nextElementSibling;
  }
  tables[id] = found;
}
const W = document.documentElement.clientWidth;
const wide = [];
for (const e of document.body.querySelectorAll('*')) {
  const r = e.getBoundingClientRect();
  if (r.width > 0 && r.right > W + 0.5) wide.push(e.tagName + ' ' + Math.round(r.right));
}
return {
  ready: document.readyState,
  title: document.title,
  sections: sections,
  tables: tables,
  width: {scroll: document.documentElement.scrollWidth, client: W, wide: wide.slice(0, 10)},
  toc: Array.from(document.querySelectorAll('nav.toc a')).map(a => a.getAttribute('href')),
  images: Array.from(document.images).map(i => ({alt: i.alt, complete: i.complete,
    width: i.naturalWidth, height: i.naturalHeight,
    shown: i.getBoundingClientRect().width})),
  resources: performance.getEntriesByType('resource').map(e => e.name),
};
"""


def load(driver: WebDriver, url: str) -> None:
    """Open ``url`` and wait until the page has loaded, its closing script included."""
    driver.get(url)  # returns after the load event ("normal" page-load strategy) ...
    deadline = time.monotonic() + 60.0
    # ... but chromedriver can return while a large data-URI page is still 'loading' on a
    # busy machine (seen in CI: a click before the page's script ran enlarged nothing)
    while (driver.script("return document.readyState;") != "complete"
           and time.monotonic() < deadline):
        time.sleep(0.1)
    assert driver.script("return document.readyState;") == "complete", url


def probe(driver: WebDriver, url: str) -> dict:
    load(driver, url)
    return driver.script(PROBE.replace("arguments_ids", json.dumps(list(SECTIONS))))


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from a PNG's IHDR chunk (read independently of the browser)."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", path
    return struct.unpack(">II", head[16:24])


@pytest.fixture(scope="module")
def browser():
    return _find_browser()


@pytest.fixture(scope="module")
def results(tmp_path_factory, browser):
    root = tmp_path_factory.mktemp("browser") / "results"
    campaigns = [str(dataset_path("campaigns", c, "campaign.toml"))
                 for c in ("s175_deep_calm", "s175_shallow_calm")]
    assert main(["compare", *campaigns, "--base", "s175", "--maneuvers", "turning:10",
                 "--out", str(root), "--quiet"]) == 0
    assert main(["simulate", "s175", "--maneuver", "zigzag", "--rudder", "10", "--quiet",
                 "--out", str(root / "zigzag")]) == 0
    assert main(["report", str(root), "--quiet"]) == 0
    return root


@pytest.fixture(scope="module")
def driver(browser, tmp_path_factory):
    d = WebDriver(*browser, profile=tmp_path_factory.mktemp("chromium-profile"))
    yield d
    d.close()


def test_report_renders_sections_and_images(results, driver):
    driver.resize(*WINDOW)
    page = probe(driver, (results / "report.html").as_uri())
    assert page["ready"] == "complete"
    assert page["title"].startswith("pmmkit study")
    for sid in SECTIONS:
        sec = page["sections"][sid]
        assert sec is not None, f"section #{sid} missing"
        assert sec["tag"] in ("H2", "NAV") and sec["visible"], sid
    # the table of contents links every section, and every link has its target
    assert {f"#{s}" for s in REPORT_SECTIONS} <= set(page["toc"])
    for href in page["toc"]:
        assert page["toc"] and driver.script(
            f"return document.getElementById({json.dumps(href[1:])}) !== null;"), href

    # nothing wider than the window: no horizontal scrolling, no element past the edge
    assert page["width"]["scroll"] <= page["width"]["client"], page["width"]
    assert page["width"]["wide"] == []

    # every PNG of the results directory is in the page once and decoded at its own size
    pngs = {p.relative_to(results).as_posix(): png_size(p) for p in results.rglob("*.png")}
    imgs = [i for i in page["images"]]
    assert sorted(i["alt"] for i in imgs) == sorted(pngs)
    for img in imgs:
        assert img["complete"] and img["width"] > 0, f"image {img['alt']} not decoded"
        assert (img["width"], img["height"]) == pngs[img["alt"]], img["alt"]
        assert img["shown"] > 0.5 * min(img["width"], 1000), f"{img['alt']} squeezed"
    assert "zigzag/zigzag.png" in pngs and "plots/turning_10_starboard.png" in pngs

    # self-contained: nothing fetched (data: URIs are not resource loads)
    assert page["resources"] == []

    # the derivative tables hold what the files hold (values x 10^3 to the SE's digit)
    deep = json.loads((results / "s175_deep_calm" / "derivatives.json").read_text())
    derivs = [t for t in page["tables"]["derivatives"] if t["head"][0] == "name"]
    assert len(derivs) == 2
    assert [r[0] for r in derivs[0]["rows"]] == [d["name"] for d in deep["derivatives"]]
    for row, d in zip(derivs[0]["rows"], deep["derivatives"]):
        value = float(row[1].replace("\u2212", "-").rstrip("\u2217"))
        se = float(row[2])
        assert abs(value - 1e3 * d["value"]) <= 0.51 * 10 ** -_decimals(row[2]), d["name"]
        assert se == pytest.approx(1e3 * d["std_error"], abs=0.51 * 10 ** -_decimals(row[2]))
    yv = next(r for r in derivs[0]["rows"] if r[0] == "Yv" and r[4] == "static drift")
    truth = json.loads(dataset_path("campaigns", "s175_deep_calm", "truth.json").read_text())
    assert float(yv[1].replace("\u2212", "-")) == pytest.approx(
        1e3 * truth["derivatives"]["Yv"], rel=0.01)

    # provenance once per condition, one row per run
    prov = page["tables"]["provenance"]
    assert len(prov) == 2
    assert [r[0] for r in prov[0]["rows"]] == [r["label"] for r in deep["runs"]]

    # IMO: each criterion names its test and side; verdicts as the files say
    imo = json.loads((results / "s175_deep_calm" / "imo.json").read_text())["imo"]
    shallow = json.loads((results / "s175_shallow_calm" / "imo.json").read_text())["imo"]
    tables = page["tables"]["imo"]
    assert len(tables) == 3  # two conditions and the zig-zag run of simulate
    deep_t, shallow_t = tables[0], tables[1]
    assert deep_t["head"] == ["criterion", "test, side", "value", "limit", "verdict"]
    crit = [k for k, c in imo.items() if c["limit"] is not None]
    assert len(deep_t["rows"]) == len(crit)
    for row, k in zip(deep_t["rows"], crit):
        c = imo[k]
        assert row[1].startswith(c["test"])
        # the verdict word of the file (pmmkit.simulation.imo.verdict), then its note
        assert row[4].startswith(c["verdict"])
        if c.get("extrapolated"):
            assert row[4] == c["verdict"] + c["extrapolated"]
        elif c["verdict"] in ("pass", "fail"):
            assert row[4] == c["verdict"]
    assert all(r[4].startswith("not assessed" + "not applicable as a deep-water criterion")
               for r in shallow_t["rows"])
    assert all(c.get("not_applicable") for c in shallow.values() if c["limit"] is not None)
    assert "zigzag10_overshoot_1_deg" in crit and any(
        r[1].startswith("10/10 zig-zag") for r in deep_t["rows"])


def _decimals(text: str) -> int:
    return len(text.split(".")[1]) if "." in text else 0


def test_report_fits_an_a4_page_when_printed(results, driver):
    """The print stylesheet: at the width of an A4 page nothing sticks out, and the browser
    prints a PDF of several pages."""
    driver.resize(*WINDOW)
    load(driver, (results / "report.html").as_uri())
    driver.cdp("Emulation.setEmulatedMedia", {"media": "print"})
    driver.cdp("Emulation.setDeviceMetricsOverride", {"width": A4_CSS_PX, "height": 1100,
                                                      "deviceScaleFactor": 1, "mobile": False})
    try:
        width = driver.script("return {scroll: document.documentElement.scrollWidth, "
                              "client: document.documentElement.clientWidth};")
        assert width["scroll"] <= width["client"], width
        hidden = driver.script("return getComputedStyle(document.querySelector('nav.toc'))"
                               ".breakAfter;")
        assert hidden == "page"  # the contents on their own page
    finally:
        driver.cdp("Emulation.clearDeviceMetricsOverride", {})
        driver.cdp("Emulation.setEmulatedMedia", {"media": ""})
    pdf = driver.print_pdf()
    assert pdf[:5] == b"%PDF-"
    pages = len(re.findall(rb"/Type\s*/Page[^s]", pdf))
    assert pages >= 10


def test_click_enlarges_a_figure(results, driver):
    driver.resize(*WINDOW)
    load(driver, (results / "report.html").as_uri())
    got = driver.script("""
      const img = document.querySelector('figure img');
      img.click();
      const box = document.getElementById('lightbox');
      const big = box && box.querySelector('img');
      const shown = big && big.src === img.src;
      document.body.click();
      return {shown: !!shown, closed: document.getElementById('lightbox') === null};""")
    assert got == {"shown": True, "closed": True}


def test_screenshot_is_not_blank(results, driver):
    import matplotlib.image as mpimg

    load(driver, (results / "report.html").as_uri())
    shot = driver.screenshot()
    assert shot[:8] == b"\x89PNG\r\n\x1a\n"
    pixels = mpimg.imread(io.BytesIO(shot), format="png")
    assert pixels.shape[1] == WINDOW[0] and pixels.shape[0] > 0
    assert pixels[..., :3].std() > 0.05  # text and tables, not an empty page


def test_probe_detects_a_broken_image(results, driver, tmp_path):
    """The image check can fail: a report whose first image data is corrupt shows width 0."""
    text = (results / "report.html").read_text(encoding="utf-8")
    broken, n = re.subn(r"data:image/png;base64,[A-Za-z0-9+/=]+",
                        "data:image/png;base64,iVBORw0KGgoAAAAAAAAAAAAA", text, count=1)
    assert n == 1
    page_file = tmp_path / "broken.html"
    page_file.write_text(broken, encoding="utf-8")
    page = probe(driver, page_file.as_uri())
    widths = [i["width"] for i in page["images"]]
    assert widths[0] == 0 and all(w > 0 for w in widths[1:])
