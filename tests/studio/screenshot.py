"""Write docs/studio.png: the studio after a whole-body drag, in Debian's chromium.

Run: PYTHONPATH=. python tests/studio/screenshot.py docs/studio.png
"""

import sys
import time

import numpy as np
from playwright.sync_api import sync_playwright

from calfarm_kin.studio import Studio

ARGS = [
    "--no-sandbox",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1",
]


def main(out: str) -> None:
    studio = Studio(port=0)
    try:
        studio.set_method("wholebody")
        studio.widgets.method.value = "wholebody"
        target = studio.robot.pinch_point(studio.q, "left") + np.array([0.08, 0.03, -0.09])
        studio.targets["left"].position = target
        studio.drag("left", target)
        studio.wait_idle(120)
        studio.widgets.clouds[("left", True)].value = True
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 800})
            page.goto(studio.url)
            page.add_style_tag(content=".mantine-Notifications-root { display: none; }")
            time.sleep(12)  # software WebGL: meshes decoded and drawn
            page.screenshot(path=out)
            browser.close()
        print(studio.last.report())
    finally:
        studio.close()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "docs/studio.png")
