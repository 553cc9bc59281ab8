"""Size and write time of report.html (issue 16: at most 6 MB, at most 2 s for the
default run), and, with --screenshot, the README's picture of it taken by headless
Chromium (the browser the tests drive: tests/motplan/test_report_browser.py).

Run: ``python benchmarks/bench_report.py RUN_DIR [--repeat 3] [--screenshot PNG]``
(RUN_DIR from ``motplan run --out RUN_DIR``; the README's numbers: the default run; its
picture: ``motplan run examples/puma560_workcell.toml``, written to
examples/figures/report.png).
The first write in a process also compresses plotly.js (about 0.16 s); both are printed.
"""
from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from motplan.report import write_report  # noqa: E402


def screenshot(page: Path, png: Path, width=1500, height=1850) -> dict:
    """Open ``page`` in headless Chromium (WebGL on SwiftShader), wait for it, write a
    PNG of the window; returns the page's own load timings [ms]."""
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service
    o = Options()
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--hide-scrollbars",
              "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
              f"--window-size={width},{height}"):
        o.add_argument(a)
    o.binary_location = shutil.which("chromium")
    d = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=o)
    try:
        d.get(page.resolve().as_uri())
        t0 = time.monotonic()
        while not d.execute_script("return window.motplanReport && window.motplanReport.ready"):
            if time.monotonic() - t0 > 120:
                raise RuntimeError("the report did not load in 120 s")
            time.sleep(0.2)
        # a brush on z1 (the fastest half of the members), as an engineer would start
        d.execute_script("const gd = document.getElementById('parcoords');"
                         "const v = gd.data[0].dimensions[2].values.slice().sort((a, b) => a - b);"
                         "Plotly.restyle(gd, {'dimensions[2].constraintrange': "
                         "[[v[0], v[Math.floor(v.length / 2)]]]});")
        time.sleep(1.0)
        d.execute_script("document.getElementById('verdicts').style.display = 'none'")
        time.sleep(0.5)
        d.save_screenshot(str(png))
        return d.execute_script("return window.motplanReport.timings")
    finally:
        d.quit()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--screenshot", type=Path, help="write a PNG of the page here")
    args = ap.parse_args()
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        path = write_report(args.run_dir)
        times.append(time.perf_counter() - t0)
    size = path.stat().st_size
    print(f"{path}: {size / 1e6:.2f} MB; write {times[0]:.2f} s the first time in a process "
          f"(plotly.js compressed or read from the cache), then " + ", ".join(f"{t:.2f}" for t in times[1:]) + " s")
    if args.screenshot:
        tm = screenshot(path, args.screenshot)
        from PIL import Image  # kept small for the repository: 1100 px wide, 256 colours
        im = Image.open(args.screenshot).convert("RGB")
        im = im.resize((1100, round(im.size[1] * 1100 / im.size[0])), Image.LANCZOS)
        im.quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(args.screenshot,
                                                                        optimize=True)
        print(f"{args.screenshot}: written; the page's load timings [ms]: {tm}")


if __name__ == "__main__":
    main()
