"""Each HTML page of a built report rendered to PNG by headless Chromium, as a reader without network
sees it (``make screenshots``; not part of ``make test``: Chromium is a system package, Debian's
``chromium`` or ``chromium-headless-shell``).

    python -m report.screenshots [OUT_DIR [SHOTS_DIR]] [--height PX]

writes SHOTS_DIR/<page>.png (default runs/screenshots) for every OUT_DIR/*.html (default
report/out), 1280 px wide and ``--height`` px tall (default 6000: the top of the page, its summary,
definitions, first figure and headline table). Exit codes: 0 written, 2 no Chromium on PATH (the
line says which names were looked for), bad folder or a page that did not render.
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

#: the executables looked for on PATH, in this order
BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
WIDTH = 1280


def browser() -> str | None:
    """The first of :data:`BROWSERS` on PATH, or None."""
    return next((p for p in map(shutil.which, BROWSERS) if p), None)


def shoot(exe: str, page: Path, png: Path, height: int, timeout: float = 120.0) -> None:
    """Render ``page`` into ``png`` (RuntimeError naming the page if no PNG came out)."""
    with tempfile.TemporaryDirectory() as profile:
        cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
               f"--user-data-dir={profile}", f"--window-size={WIDTH},{height}",
               f"--screenshot={png}", page.resolve().as_uri()]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0 or not png.is_file() or png.stat().st_size == 0:
        raise RuntimeError(f"{page}: {exe} wrote no PNG (exit {proc.returncode}): "
                           f"{proc.stderr.strip().splitlines()[-1:]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m report.screenshots", description=__doc__.split("\n")[0])
    ap.add_argument("out", nargs="?", default="report/out", help="the report folder (*.html)")
    ap.add_argument("shots", nargs="?", default="runs/screenshots", help="where the PNGs go")
    ap.add_argument("--height", type=int, default=6000, help="page height in px, in [200, 16000]")
    args = ap.parse_args(argv)
    if not 200 <= args.height <= 16000:
        print(f"--height: {args.height} is outside [200, 16000]", file=sys.stderr)
        return 2
    pages = sorted(Path(args.out).glob("*.html"))
    if not pages:
        print(f"{args.out}: no *.html (build the report first: make report)", file=sys.stderr)
        return 2
    exe = browser()
    if exe is None:
        print(f"no headless Chromium on PATH (looked for {', '.join(BROWSERS)}): install Debian's "
              "chromium-headless-shell (apt-get install chromium-headless-shell); nothing rendered",
              file=sys.stderr)
        return 2
    shots = Path(args.shots)
    shots.mkdir(parents=True, exist_ok=True)
    for page in pages:
        png = shots / f"{page.stem}.png"
        try:
            shoot(exe, page, png, args.height)
        except (RuntimeError, subprocess.TimeoutExpired, OSError) as exc:
            print(f"{page}: not rendered: {exc}", file=sys.stderr)
            return 2
        print(f"wrote {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
