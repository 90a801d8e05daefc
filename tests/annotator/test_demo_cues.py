"""The demo's simulated cue tiers: imported per monologue by seed_demo, as the demo crowd saw them."""

import importlib.util
import io
from pathlib import Path

import pandas as pd
import pytest

from annotator.cue_selectors import cue_table
from annotator.demo import seed_demo_cues
from annotator.demo_cues import demo_cue_intervals
from annotator.models import Cue, CueSource
from modeling.engine.cues import CUES_COLUMNS
from studies.models import Study

pytestmark = pytest.mark.django_db
SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "make_demo_responses.py"


def demo_script():
    spec = importlib.util.spec_from_file_location("make_demo_responses", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_cue_is_placed_inside_its_step_and_one_without_time_is_left_out():
    tiers = {
        "gaze": [{"step": 2, "object": "mug", "from": 0.25, "to": 0.75}],
        "gesture": [
            {"step": 1, "object": "kettle", "from": 0.1, "to": 0.9},
            {"step": 3, "object": "spoon", "from": 0.1, "to": 0.9},  # step 3 has no time yet
            {"step": 4, "object": "spoon", "from": 0.1, "to": 0.9},  # beyond the steps
        ],
    }
    bounds = [(0.0, 1.0), (1.0, 3.0), (3.0, 3.0)]
    assert demo_cue_intervals(tiers, bounds) == [
        ("gesture", "kettle", 0.1, 0.9),
        ("gaze", "mug", 1.5, 2.5),
    ]


def test_seed_demo_imports_one_tier_set_per_monologue_and_the_crowd_saw_the_same_cues(
    seeded_demo,
):
    study = Study.objects.get(slug="tea-kitchen")
    sources = CueSource.objects.filter(monologue__study=study).order_by("monologue__order")
    assert [(s.monologue.slug, s.imported_name, s.annotator_id) for s in sources] == [
        ("m1", "tea-kitchen-m1-cues.eaf", None),
        ("m2", "tea-kitchen-m2-cues.eaf", None),
        ("m3", "tea-kitchen-m3-cues.eaf", None),
    ]
    assert Cue.objects.filter(source__monologue__study=study).count() == 20
    assert set(Cue.objects.values_list("kind__name", flat=True)) == {"gaze", "gesture"}
    # The first demo study has no cues: its runs stay linguistic only.
    assert not CueSource.objects.filter(monologue__study=seeded_demo).exists()
    # Step 22 on the seeded study's recordings gives exactly the cues the committed crowd was
    # drawn with (scripts/make_demo_responses.py lays each step out as one second).
    script = demo_script()
    expected = script.demo_cue_table("tea-kitchen", script.demo_linguistic("tea-kitchen"))
    seeded = pd.DataFrame(cue_table(study=study), columns=list(CUES_COLUMNS))
    key = ["monologue", "utterance", "object"]
    pd.testing.assert_frame_equal(
        seeded.sort_values(key).reset_index(drop=True),
        expected.sort_values(key).reset_index(drop=True),
        check_dtype=False,
    )
    # Seeding again imports nothing twice.
    seed_demo_cues(study=study, stdout=io.StringIO())
    assert CueSource.objects.filter(monologue__study=study).count() == 3
