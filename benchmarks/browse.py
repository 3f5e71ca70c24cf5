"""Cost of ``amodal browse``: building the site of generated 640x480 images, its size against the
dataset's, and how fast its index becomes interactive in headless Chromium.

The dataset is ``--images`` generated images (``--images / 5`` scenes x 5 views, 640x480,
3-15 objects, foam 0-6 cm: the generator's defaults), made once into ``--data`` (kept, and
resumed if a run was killed). The build is timed cold (an empty site) and again with nothing
changed. The index is loaded from the file system in a fresh headless Chromium three times;
"interactive" is when its script has drawn the first page of thumbnails (``performance.now()``
from navigation start) and "first screen" when the thumbnails in the window have loaded. The
same is measured for an index of 10 times as many rows (the rows repeated; a check that a
10,000-image index stays quick, pictures shared).

    python -m benchmarks.browse [--images 1000] [--data DIR] [--workers 2] [--screenshots DIR]
"""
from __future__ import annotations

import argparse
import json
import shutil
import statistics
import tempfile
import time
from pathlib import Path

import manifests
from amodal.browse import SiteConfig, build_site, headless
from amodal.browse.pages import INDEX_DATA, data_script

VIEWS = 5


def dataset(folder: Path, images: int, workers: int) -> Path:
    """The generated benchmark dataset in ``folder`` (made, or resumed, when not finished)."""
    from datagen.config import GenerateConfig  # not in the site's worker processes
    from datagen.pipeline import run as generate
    if (folder / "manifest.json").exists():
        return folder / "manifest.json"
    config = GenerateConfig(scenes=max(1, images // VIEWS), views=VIEWS, width=640, height=480, seed=7)
    return generate(config, folder, workers=workers)


def index_times(index: Path, loads: int = 3) -> list[tuple[float, float]]:
    """(interactive, first screen loaded) in ms from navigation start, for ``loads`` fresh loads."""
    times = []
    for _ in range(loads):
        with headless.chromium() as driver:
            driver.get(headless.url(index))
            headless.wait_ready(driver, timeout=60)
            assert headless.errors(driver) == [] and headless.broken_images(driver) == []
            times.append((driver.execute_script("return window.BROWSE_READY_MS;"),
                          driver.execute_script("return performance.now();")))
    return times


def tenfold_index(site: Path, out: Path) -> Path:
    """A copy of ``site``'s index whose rows are repeated 10 times (pictures linked, not copied)."""
    text = (site / INDEX_DATA).read_text()
    data = json.loads(text[text.index("=") + 1:].strip().rstrip(";"))
    data["rows"] = data["rows"] * 10
    (out / "data").mkdir(parents=True)
    (out / INDEX_DATA).write_text(data_script("BROWSE_INDEX", data))
    shutil.copy(site / "index.html", out / "index.html")
    for folder in ("assets", "thumbs"):
        (out / folder).symlink_to((site / folder).resolve())
    return out / "index.html"


def screenshots(site: Path, folder: Path) -> None:
    """PNGs of the index (sorted most hidden first) and of the first image page, for the README."""
    folder.mkdir(parents=True, exist_ok=True)
    with headless.chromium(1280, 860) as driver:
        driver.get(headless.url(site / "index.html") + "#sort=hidden")
        headless.wait_ready(driver)
        driver.save_screenshot(str(folder / "browse_index.png"))
        driver.find_element("css selector", "#grid .card").click()
        headless.wait_ready(driver)
        driver.set_window_size(1280, 1500)
        driver.save_screenshot(str(folder / "browse_image.png"))


def median_pair(times: list[tuple[float, float]]) -> str:
    return (f"{statistics.median(t[0] for t in times):.0f} ms interactive, "
            f"{statistics.median(t[1] for t in times):.0f} ms first screen of thumbnails "
            f"(median of {len(times)}; first load {times[0][0]:.0f} / {times[0][1]:.0f} ms)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--images", type=int, default=1000, help="generated images (default 1000)")
    parser.add_argument("--data", default=None, help="folder of the generated dataset, kept between runs "
                                                     "(default: a temporary one)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--screenshots", default=None, metavar="DIR",
                        help="also save browse_index.png and browse_image.png here")
    args = parser.parse_args()
    reason = headless.missing()
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(args.data) if args.data else Path(tmp) / "data"
        manifest = dataset(data, args.images, args.workers)
        ds_bytes = sum(s["bytes"] for s in manifests.read_manifest(manifest)["shards"])
        images = manifests.read_manifest(manifest)["stats"]["num_images"]
        site = Path(tmp) / "site"
        start = time.perf_counter()
        built = build_site(SiteConfig(manifest, site, workers=args.workers))
        cold = time.perf_counter() - start
        start = time.perf_counter()
        again = build_site(SiteConfig(manifest, site, workers=args.workers))
        warm = time.perf_counter() - start
        print(f"dataset: {images} images 640x480, {ds_bytes / 1e6:.1f} MB of shards")
        print(f"build, {args.workers} workers: {cold:.1f} s ({images / cold:.1f} images/s); "
              f"again with nothing changed: {warm:.2f} s ({again.drawn} chunks drawn)")
        print(f"site: {built.bytes / 1e6:.1f} MB = {100 * built.bytes / ds_bytes:.1f} % of the dataset "
              f"({built.bytes / images / 1e3:.0f} KB per image)")
        if reason is not None:
            print(f"index load time: not measured ({reason})")
            return
        print(f"index ({images} rows): " + median_pair(index_times(built.index)))
        big = tenfold_index(site, Path(tmp) / "tenfold")
        print(f"index ({10 * images} rows): " + median_pair(index_times(big)))
        if args.screenshots:
            screenshots(site, Path(args.screenshots))
            print(f"screenshots: {args.screenshots}/browse_index.png, browse_image.png")


if __name__ == "__main__":
    main()
