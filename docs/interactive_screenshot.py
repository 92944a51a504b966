"""How docs/interactive.png was made: the interactive session of case B in headless Chromium
(Debian's chromium and chromium-driver, selenium) at 1400 x 900, its controls opened as a user
opens them, pushed with the default push (held), and the page saved after 1 s.

    .venv/bin/python docs/interactive_screenshot.py
"""

import shutil
import threading
import time
from pathlib import Path

from pydrake.geometry import Meshcat, MeshcatParams
from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service

from kdhd_drake.app.interactive import MeshcatControls, Session
from kdhd_drake.scenario.files import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main():
    meshcat = Meshcat(MeshcatParams(host="localhost"))
    s = Session(load_scenario(ROOT / "scenarios" / "case_b.yaml"), meshcat=meshcat)
    controls = MeshcatControls(s, meshcat, "/tmp/interactive_screenshot")  # (the camera on the robot)
    url, done = meshcat.web_url(), threading.Event()

    def browse():
        options = Options()
        options.binary_location = shutil.which("chromium")
        for a in ("--headless=new", "--no-sandbox", "--no-first-run", "--disable-dev-shm-usage", "--window-size=1400,900",
                  "--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"):
            options.add_argument(a)
        browser = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
        try:
            browser.get(url)
            time.sleep(4.0)
            browser.execute_script("const b = document.querySelector('.dg.main .close-button'); if (b) b.click();")
            s.push()
            s._push_until = s.t + 10.0  # held, for the picture
            time.sleep(1.0)
            browser.save_screenshot(str(ROOT / "docs" / "interactive.png"))
        finally:
            browser.quit()
            done.set()

    threading.Thread(target=browse, daemon=True).start()
    while not done.is_set():
        s.advance(0.05, realtime=True, poll=controls.poll)
    print("wrote docs/interactive.png")


if __name__ == "__main__":
    main()
