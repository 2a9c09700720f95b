"""Open a run's report in headless Chromium and check that every image loaded.

Usage::

    python benchmarks/report_in_chromium.py RUN_DIR [--screenshot FILE] [--width PX]
                                                    [--top FILE]

The report page itself has no script. A probe copy of it is written to a temporary folder with
a ``<base>`` pointing at ``RUN_DIR/report/`` and a small onload script that marks every
``<img>`` with whether it decoded (``naturalWidth > 0``) and records the page's width and
height; Chromium's ``--dump-dom`` prints the marked DOM, which is parsed here. ``--screenshot``
writes a full-page screenshot of the real page; ``--top`` writes what a reader sees first, the
``--width`` x 900 top screen (``docs/report_1400.png``, ``docs/report_900.png``). The page must
not scroll sideways at the window width (wide tables scroll inside their own boxes):
``overflow`` is the number of pixels it does.
Exit code 0 when the page has images, all of them loaded and nothing overflows, 1 otherwise, 2
on bad usage.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
from html.parser import HTMLParser
from pathlib import Path
from typing import NoReturn

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--hide-scrollbars",
]
PROBE = """<script>
window.addEventListener("load", function () {
  for (const img of document.images) {
    img.setAttribute("data-loaded", String(img.complete && img.naturalWidth > 0));
    img.setAttribute("data-natural", img.naturalWidth + "x" + img.naturalHeight);
  }
  document.body.setAttribute("data-height", String(document.documentElement.scrollHeight));
  document.body.setAttribute("data-width", String(document.documentElement.scrollWidth));
  document.body.setAttribute("data-window", String(window.innerWidth));
  const summary = document.getElementById("summary");
  if (summary) {
    const bottom = summary.getBoundingClientRect().bottom + window.scrollY;
    document.body.setAttribute("data-summary-bottom", String(Math.ceil(bottom)));
  }
  document.body.setAttribute("data-probe", "done");
});
</script>"""
MAX_HEIGHT = 16000
TOP_SCREEN = (1400, 900)
"""Window of the top-screen screenshot [CSS px]: a laptop's first screen."""


class _Images(HTMLParser):
    """Collect ``<img>`` attributes and the probe's marks from a dumped DOM."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[dict[str, str | None]] = []
        self.body: dict[str, str | None] = {}

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "img":
            self.images.append(dict(attrs))
        elif tag == "body":
            self.body = dict(attrs)


def _usage_error(message: str) -> NoReturn:
    """Print ``message`` to stderr and exit with code 2."""
    print(message, file=sys.stderr)
    raise SystemExit(2)


def find_chromium() -> str:
    """Path of a Chromium executable.

    Returns
    -------
    str
        The executable.

    Raises
    ------
    SystemExit
        With code 2 when none is installed.
    """
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    _usage_error("no chromium found: apt-get update && apt-get install -y chromium")


def _run(chromium: str, profile: Path, args: list[str], timeout: float) -> str:
    """Run Chromium once with the fixed flags and a private profile; return its stdout."""
    cmd = [chromium, *FLAGS, f"--user-data-dir={profile}", *args]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"chromium exited {done.returncode}: {done.stderr[-2000:]}")
    return done.stdout


def check_report(
    run_dir: Path, screenshot: Path | None = None, width: int = 1280, timeout: float = 90.0
) -> dict[str, object]:
    """Load ``run_dir/report/index.html`` in headless Chromium and report on its images.

    Parameters
    ----------
    run_dir : Path
        Run folder holding ``report/index.html``.
    screenshot : Path or None, optional
        Where to write a full-page PNG screenshot; None for no screenshot.
    width : int, optional
        Browser window width in CSS pixels.
    timeout : float, optional
        Seconds allowed for each Chromium run.

    Returns
    -------
    dict
        ``images`` (count), ``loaded`` (count), ``failed`` (list of src), ``height`` and
        ``width`` (page size in pixels), ``overflow`` (pixels the page scrolls sideways),
        ``summary_bottom`` (where the findings box ends, pixels from the top; None without
        one), ``seconds`` and ``screenshot`` (path or None).
    """
    page = (Path(run_dir) / "report" / "index.html").resolve()
    if not page.is_file():
        _usage_error(f"{page} does not exist: build the report first")
    chromium = find_chromium()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="report-probe-") as tmp:
        tmp_dir = Path(tmp)
        html = page.read_text(encoding="utf-8")
        base = f'<base href="{page.parent.as_uri()}/">'
        probe_html = html.replace("<head>", "<head>" + base, 1).replace(
            "</body>", PROBE + "</body>"
        )
        probe = tmp_dir / "probe.html"
        probe.write_text(probe_html, encoding="utf-8")
        dom = _run(
            chromium,
            tmp_dir / "profile",
            [
                f"--window-size={width},1000",
                "--virtual-time-budget=10000",
                "--dump-dom",
                probe.as_uri(),
            ],
            timeout,
        )
        parser = _Images()
        parser.feed(dom)
        if parser.body.get("data-probe") != "done":
            raise RuntimeError("the probe script did not run before the DOM was dumped")
        height = int(parser.body.get("data-height") or 2000)
        if screenshot is not None:
            screenshot = Path(screenshot).resolve()
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            _run(
                chromium,
                tmp_dir / "profile",
                [
                    f"--window-size={width},{min(height, MAX_HEIGHT)}",
                    f"--screenshot={screenshot}",
                    "--virtual-time-budget=10000",
                    page.as_uri(),
                ],
                timeout,
            )
    failed = [str(i.get("src")) for i in parser.images if i.get("data-loaded") != "true"]
    scroll_width = int(parser.body.get("data-width") or width)
    window = int(parser.body.get("data-window") or width)
    return {
        "images": len(parser.images),
        "loaded": len(parser.images) - len(failed),
        "failed": failed,
        "sizes": {str(i.get("src")): i.get("data-natural") for i in parser.images},
        "height": height,
        "width": scroll_width,
        "overflow": max(scroll_width - window, 0),
        "summary_bottom": int(parser.body["data-summary-bottom"])
        if parser.body.get("data-summary-bottom")
        else None,
        "seconds": round(time.perf_counter() - start, 2),
        "screenshot": str(screenshot) if screenshot is not None else None,
    }


def top_screenshot(run_dir: Path, target: Path, timeout: float = 90.0,
                   width: int = TOP_SCREEN[0]) -> Path:
    """Screenshot of the report's top screen, ``width`` by :data:`TOP_SCREEN`'s height pixels,
    in headless Chromium.

    Parameters
    ----------
    run_dir : Path
        Run folder holding ``report/index.html``.
    target : Path
        PNG to write.
    timeout : float, optional
        Seconds allowed for the Chromium run.
    width : int, optional
        Window width [CSS px] (default that of :data:`TOP_SCREEN`).

    Returns
    -------
    Path
        ``target``, resolved.
    """
    page = (Path(run_dir) / "report" / "index.html").resolve()
    if not page.is_file():
        _usage_error(f"{page} does not exist: build the report first")
    target = Path(target).resolve()
    target.parent.mkdir(parents=True, exist_ok=True)
    height = TOP_SCREEN[1]
    with tempfile.TemporaryDirectory(prefix="report-top-") as tmp:
        _run(
            find_chromium(),
            Path(tmp) / "profile",
            [
                f"--window-size={width},{height}",
                f"--screenshot={target}",
                "--virtual-time-budget=10000",
                page.as_uri(),
            ],
            timeout,
        )
    return target


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point.

    Parameters
    ----------
    argv : list of str or None
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when every image loaded, 1 otherwise.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument(
        "--screenshot", type=Path, default=None, help="full-page PNG to write (default: none)"
    )
    parser.add_argument("--width", type=int, default=1280)
    parser.add_argument(
        "--top", type=Path, default=None,
        help="PNG of the top screen, --width x 900 (default: none)"
    )
    args = parser.parse_args(argv)
    result = check_report(args.run_dir, args.screenshot, args.width)
    if args.top is not None:
        result["top"] = str(top_screenshot(args.run_dir, args.top, width=args.width))
    print(json.dumps(result, indent=1))
    ok = result["images"] > 0 and not result["failed"]
    print("all images loaded" if ok else "SOME IMAGES DID NOT LOAD")
    if result["overflow"]:
        print(f"THE PAGE SCROLLS SIDEWAYS by {result['overflow']} px at {args.width} px")
    return 0 if ok and not result["overflow"] else 1


if __name__ == "__main__":
    sys.exit(main())
