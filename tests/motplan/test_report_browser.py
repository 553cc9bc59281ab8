"""report.html in a real browser: headless Chromium from the distribution's packages
(``chromium``, ``chromium-driver``; ``.ci/run`` installs them) driven by selenium.
Without a browser (or without selenium) these tests skip and say why.

The page is the one ``motplan run`` wrote into the session's small run (``cli_run``),
opened from ``file://``. The expected numbers (members, the count inside a brush, the
curves) are computed here from ``result.json`` and the numpy model, not read back from
the page.
"""
from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import numpy as np
import pytest

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser")) if p), None)
DRIVER = shutil.which("chromedriver")
try:
    import selenium  # noqa: F401
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    WHY = None if CHROMIUM and DRIVER else (
        "no headless Chromium: apt-get install chromium chromium-driver (.ci/run does)")
except ImportError:
    WHY = "selenium is not installed (pip install -e '.[test]')"

pytestmark = pytest.mark.skipif(WHY is not None, reason=WHY or "")

ALLOWED_SCHEMES = ("file:", "data:", "blob:")
LOAD_TIMEOUT = 90.0  # s: the 2-core test machine under load took 9.5 s for the default run


def chrome_options(width=1500, height=1100) -> "Options":
    """Headless Chromium with WebGL on SwiftShader (no GPU) and the browser's console and
    network (performance) logs kept for the checks."""
    o = Options()
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
              "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
              f"--window-size={width},{height}"):
        o.add_argument(a)
    o.binary_location = CHROMIUM
    o.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    return o


def wait_ready(driver, timeout=LOAD_TIMEOUT):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        st = driver.execute_script("const r = window.motplanReport; "
                                   "return r ? [r.ready, r.error || null] : null")
        if st and st[1]:
            raise AssertionError(f"the report failed to start: {st[1]}")
        if st and st[0]:
            return
        time.sleep(0.1)
    raise AssertionError(f"report not ready after {timeout} s")


def wait_for(driver, script, expected, timeout=20.0):
    t0, got = time.monotonic(), None
    while time.monotonic() - t0 < timeout:
        got = driver.execute_script(script)
        if got == expected:
            return got
        time.sleep(0.1)
    return got


@pytest.fixture(scope="module")
def page(cli_run, tmp_path_factory):
    """The small run's report opened in headless Chromium: ``driver``, ``result``,
    ``logs`` (browser console and network events of the load)."""
    folder = tmp_path_factory.mktemp("report-page")
    report = folder / "report.html"
    shutil.copy(cli_run.path / "report.html", report)  # other tests refine the run folder
    driver = webdriver.Chrome(service=Service(DRIVER), options=chrome_options())
    try:
        driver.get(report.as_uri())
        wait_ready(driver)
        logs = {"browser": driver.get_log("browser"), "performance": driver.get_log("performance")}
        yield type("Page", (), {"driver": driver, "result": cli_run.result, "logs": logs,
                                "path": report})
    finally:
        driver.quit()


def expected_members(result) -> list[tuple[str, list]]:
    """(key, objectives) of every member the report must hold: each front's members,
    the accepted refined picks and polished motions (from result.json)."""
    out = []
    for alg, e in result["algorithms"].items():
        out += [(f"{alg}:{k}", f) for k, f in enumerate(e["front"]["f"])]
    for alg, e in result["algorithms"].items():
        if e.get("refined") and e["refined"]["accepted"]:
            out.append((f"{alg}:refined", e["refined"]["f"]))
    for j, s in enumerate((result.get("polish") or {}).get("solutions") or []):
        if s["accepted"]:
            out.append((f"polish:{j}", s["f"]))
    return out


def test_loads_offline_with_no_console_error_and_no_network_request(page):
    severe = [e for e in page.logs["browser"] if e["level"] == "SEVERE"]
    assert not severe, severe
    urls = []
    for e in page.logs["performance"]:
        m = json.loads(e["message"])["message"]
        if m["method"] == "Network.requestWillBeSent":
            urls.append(m["params"]["request"]["url"])
    assert urls, "no request seen at all: the performance log is not working"
    assert any(u.startswith("file:") for u in urls)  # the page itself
    assert any(u.startswith("blob:") for u in urls)  # plotly.js, inflated in the page
    bad = [u[:80] for u in urls if not u.startswith(ALLOWED_SCHEMES)]
    assert not bad, bad


def test_parallel_coordinates_hold_every_front_member(page):
    want = expected_members(page.result)
    d = page.driver
    n_dims = d.execute_script("return document.getElementById('parcoords').data[0].dimensions.length")
    lengths = d.execute_script("return document.getElementById('parcoords').data[0].dimensions"
                               ".map(function (x) { return x.values.length; })")
    assert lengths == [len(want)] * n_dims
    keys = d.execute_script("return window.motplanReport.filtered()")  # no brush: all of them
    assert sorted(keys) == sorted(k for k, _ in want)
    assert d.find_element(By.ID, "count").text == str(len(want))
    assert d.find_element(By.ID, "total").text == str(len(want))
    rows = d.find_elements(By.CSS_SELECTOR, "#members tbody tr")
    assert len(rows) == len(want)


def test_a_brush_on_z1_filters_the_table_to_the_members_inside_it(page):
    d = page.driver
    z1 = np.array([f[0] for _, f in expected_members(page.result)])
    # the brush's ends halfway between distinct values: members share durations (the
    # seeds', the bounds'), and one lying on an end is in or out by plotly's float32
    u = np.unique(z1)
    i, j = max(1, int(0.2 * len(u))), min(len(u) - 2, int(0.6 * len(u)))
    lo, hi = float((u[i - 1] + u[i]) / 2), float((u[j] + u[j + 1]) / 2)
    inside = int(np.sum((z1 >= lo) & (z1 <= hi)))
    assert 0 < inside < len(z1)  # the brush must change the count
    k = d.execute_script("return document.getElementById('parcoords').data[0].dimensions"
                         ".findIndex(function (x) { return x.label.startsWith('z1'); })")
    assert k >= 0
    d.execute_script(f"Plotly.restyle('parcoords', {{'dimensions[{k}].constraintrange': "
                     f"[[{lo!r}, {hi!r}]]}})")
    got = wait_for(d, "return document.getElementById('count').textContent", str(inside))
    assert got == str(inside)
    assert len(d.find_elements(By.CSS_SELECTOR, "#members tbody tr")) == inside
    d.find_element(By.ID, "reset").click()
    assert wait_for(d, "return document.getElementById('count').textContent",
                    str(len(z1))) == str(len(z1))


def test_sorting_by_an_objective(page):
    d = page.driver
    th = [h for h in d.find_elements(By.CSS_SELECTOR, "#members thead th")
          if h.text.startswith("z2_energy")][0]
    th.click()
    keys = d.execute_script("return window.motplanReport.state.shown.map("
                            "function (i) { return window.motplanReport.data.members.key[i]; })")
    f = dict(expected_members(page.result))
    z2 = [f[k][1] for k in keys]
    assert z2 == sorted(z2)


def test_choosing_a_member_shows_its_figures(page, cli_run):
    from motplan.record import load_run
    from symbolic.numeric import physics_np
    from symbolic.trajectory import Parameterisation
    d = page.driver
    res = page.result
    alg = next(iter(res["algorithms"]))
    e = res["algorithms"][alg]
    k = next(i for i in range(len(e["front"]["x"])) if i != e["pick"]["index"])
    key = f"{alg}:{k}"
    row = d.find_element(By.CSS_SELECTOR, f"#members tbody tr[data-i='{page_index(d, key)}']")
    d.execute_script("arguments[0].scrollIntoView()", row)
    row.click()
    assert wait_for(d, "return document.getElementById('member-title').textContent"
                    ".split(':').slice(0, 2).join(':')", key) == key
    n = len(res["task"]["start"])
    wait_for(d, "return (document.getElementById('fig-motion').data || []).length", 4 * n)
    motion = d.execute_script("return document.getElementById('fig-motion').data.map("
                              "function (t) { return [t.x, t.customdata]; })")
    assert len(motion) == 4 * n
    path = d.execute_script("return document.getElementById('fig-path').data.map("
                            "function (t) { return t.type; })")
    assert path[0] == "scatter3d" and path.count("surface") >= len(res["task"]["obstacles"])
    clear = d.execute_script("return document.getElementById('fig-clearance').data.length")
    forces = d.execute_script("return document.getElementById('fig-forces').data.map("
                              "function (t) { return t.y; })")
    assert clear == len(res["task"]["obstacles"]) and len(forces) == 2
    cmds = [c.text for c in d.find_elements(By.CSS_SELECTOR, "#commands code")]
    assert any(c.startswith("motplan refine ") and c.endswith(f"--member {key}") for c in cmds)
    assert any(c.startswith("motplan export ") and c.endswith(f"--member {key}") for c in cmds)
    # the curves drawn are the member's motion: the numpy model at the plotted times
    task = load_run(cli_run.path).task
    rec = Parameterisation.from_task(task).to_record(np.asarray(e["front"]["x"][k]))
    t = np.asarray(motion[0][0])
    assert t[0] == 0 and t[-1] == pytest.approx(rec["duration"], rel=1e-6)
    ph = physics_np(task, rec, t)
    u = t / t[-1]  # the jerk jumps at the knots (either side is right): compared elsewhere
    off_knot = np.min(np.abs(u[:, None] - np.unique(rec["knots"])[None, 1:-1]), axis=1) > 1e-6
    for j in range(n):  # rows q, qd, qdd, jerk; 8-bit quantisation of each curve's range
        for r, name in enumerate(("q", "qd", "qdd", "jerk")):
            y, ref = np.asarray(motion[r * n + j][1]), ph[name][:, j]
            keep = off_knot if name == "jerk" else slice(None)
            tol = (ref.max() - ref.min()) / 255 + 1e-6
            assert np.max(np.abs(y - ref)[keep]) <= tol, (name, j)
    F = ph["forces"]
    for c in range(2):
        assert np.max(np.abs(np.asarray(forces[c]) - F[:, c])) <= np.ptp(F[:, c]) / 255 + 1e-9


def page_index(driver, key) -> int:
    return driver.execute_script("return window.motplanReport.data.members.key.indexOf(arguments[0])", key)


def test_webgl_works_under_swiftshader(page):
    d = page.driver
    renderer = d.execute_script(
        "const g = document.createElement('canvas').getContext('webgl');"
        "if (!g) return null;"
        "const x = g.getExtension('WEBGL_debug_renderer_info');"
        "return x ? g.getParameter(x.UNMASKED_RENDERER_WEBGL) : g.getParameter(g.RENDERER);")
    assert renderer is not None, "no WebGL context"
    assert "swiftshader" in renderer.lower(), renderer
    # plotly drew its WebGL traces: the 3-D scene and the parallel coordinates have canvases
    assert d.execute_script("return document.querySelectorAll('#fig-path canvas').length") > 0
    assert d.execute_script("return document.querySelectorAll('#parcoords canvas').length") > 0
    assert "WebGL is not supported" not in d.find_element(By.TAG_NAME, "body").text
    assert d.execute_script("const s = document.getElementById('fig-path')._fullLayout.scene;"
                            "return Boolean(s && s._scene && s._scene.glplot)")
    # the 3-D scene is not blank: the middle of the figure (the plot, not the legend)
    # holds the path and the obstacles
    from io import BytesIO

    import matplotlib.image as mpimg
    img = mpimg.imread(BytesIO(d.find_element(By.ID, "fig-path").screenshot_as_png))
    h, w = img.shape[:2]
    mid = img[int(0.3 * h):int(0.7 * h), int(0.3 * w):int(0.7 * w), :3]
    assert np.std(mid) > 0.02
