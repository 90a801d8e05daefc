"""How long the headphone screening takes a participant in Chromium (target: < 3 minutes).

From the calibration page to the first page of the study proper: the steady sound played for
5 s before Continue, both tests of 6 trials played to their end (12 x 4 s = 48 s of sound) and
each answer chosen 2 s after its sounds ended, against the live test server. It runs the
browser tests' own fixtures (tests/conftest.py, tests/browser/conftest.py) on the database of
DATABASE_URL (SQLite without it):

    .venv/bin/python benchmarks/headphone_screen.py
"""

import re
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# A participant's time to choose an answer once the sounds have ended, and to set the volume.
THINK_SECONDS = 2.0
CALIBRATION_SECONDS = 5.0
TARGET_SECONDS = 180.0


@pytest.mark.django_db(transaction=True)
def test_the_screenings_duration(page, demo_study, capsys):
    """Time calibration and both tests at 2 s per answer."""
    # Imported here: pytest sets Django up after this file has started as a script.
    from survey.models import Participant
    from tests.browser.test_headphone_screen import LAPTOP, screened, take_test

    screened(demo_study)
    page.set_viewport_size(LAPTOP)
    page.goto(f"/s/{demo_study.slug}/")
    page.get_by_role("button", name="I agree").click()
    page.wait_for_url(re.compile(r"/calibration/$"))
    start = time.monotonic()
    page.get_by_role("button", name="Play sound").click()
    page.wait_for_selector("[data-continue]:enabled")
    page.wait_for_timeout(CALIBRATION_SECONDS * 1000)  # setting the volume on the steady sound
    page.get_by_role("button", name="The level is comfortable: continue").click()
    take_test(page, think=THINK_SECONDS)
    take_test(page, think=THINK_SECONDS)
    page.wait_for_url(re.compile(r"/memorise/$"))
    seconds = time.monotonic() - start
    participant = Participant.objects.get()
    sounds = sum(t.stimulus.seconds for t in participant.screen_trials.select_related("stimulus"))
    with capsys.disabled():
        print(
            f"\nheadphone screening: {seconds:.1f} s in Chromium (target < {TARGET_SECONDS:.0f} s; "
            f"sounds {sounds:.1f} s, 12 answers at {THINK_SECONDS:.0f} s, "
            f"{CALIBRATION_SECONDS:.0f} s of calibration)"
        )


# The suite's fixtures, which pytest finds by itself only for files under tests/; their modules
# import models, so Django is set up (with the suite's settings) before pytest loads them.
PLUGINS = ["-p", "tests.conftest", "-p", "tests.browser.conftest"]

if __name__ == "__main__":
    import os

    import django

    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "tests.settings")
    django.setup()
    sys.exit(pytest.main([__file__, "-s", "-q", "-p", "no:cacheprovider", *PLUGINS]))
