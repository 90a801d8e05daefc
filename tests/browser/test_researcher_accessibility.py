"""axe-core on every researcher page: no critical or serious accessibility violation."""

import pytest

from tests.browser.axe import serious_violations

SLUG = "ofai-tube"


def _run_pks(slug=SLUG):
    from modeling.models import ModelRun

    runs = ModelRun.objects.filter(study__slug=slug, status=ModelRun.Status.FINISHED)
    return list(runs.order_by("pk").values_list("pk", flat=True))


def _plan_pk():
    from modeling.models import StudyPlan

    return StudyPlan.objects.filter(study__slug=SLUG).values_list("pk", flat=True).first()


def _import_job_url(status: str) -> str:
    from django.contrib.auth.models import User

    from studies.models import ImportJob

    problems = ["responses.csv:7: monologue 'm9' is not in linguistic.csv"]
    job = ImportJob.objects.create(
        kind=ImportJob.Kind.ENGINE_DATA,
        status=status,
        slug=SLUG,
        problems=problems if status == ImportJob.Status.FAILED else [],
        created_by=User.objects.get(username="researcher"),  # whose import it is
    )
    return job.get_absolute_url()


# Each page as a function of the seeded demo, so that its ids are looked up once seeded.
PAGES = {
    "study list": lambda: "/",
    "study page": lambda: f"/studies/{SLUG}/",
    "new study": lambda: "/studies/new/",
    "import bundle": lambda: "/studies/import/",
    "study texts": lambda: f"/studies/{SLUG}/edit/",
    "duplicate study": lambda: f"/studies/{SLUG}/duplicate/",
    "people": lambda: f"/studies/{SLUG}/people/",
    "scene": lambda: f"/studies/{SLUG}/scene/",
    "objects": lambda: f"/studies/{SLUG}/objects/",
    "monologues": lambda: f"/studies/{SLUG}/monologues/",
    "distractors": lambda: f"/studies/{SLUG}/distractors/",
    "survey dashboard": lambda: f"/survey/{SLUG}/",
    "survey settings": lambda: f"/survey/{SLUG}/settings/",
    "rating item": lambda: f"/survey/{SLUG}/rating/",
    "data rights": lambda: f"/survey/{SLUG}/data-rights/",
    "audit log": lambda: f"/survey/{SLUG}/audit/",
    "survey on Prolific": lambda: f"/survey/{SLUG}/prolific/",
    "annotation set-up": lambda: f"/annotate/{SLUG}/manage/",
    "agreement and disagreements": lambda: f"/annotate/{SLUG}/agreement/",
    # The demo's second study has three annotators' work: its list of disagreements is full.
    "disagreements with data": lambda: "/annotate/tea-kitchen/agreement/",
    "agreement, every item": lambda: "/annotate/tea-kitchen/agreement/?show=all",
    "model runs": lambda: f"/modeling/{SLUG}/",
    "run report": lambda: f"/modeling/{SLUG}/runs/{_run_pks()[0]}/",
    # The demo's second study has a run trained on both studies: more models, more rows.
    "transfer run report": lambda: f"/modeling/tea-kitchen/runs/{_run_pks('tea-kitchen')[-1]}/",
    "compare": lambda: f"/modeling/{SLUG}/compare/?a={_run_pks()[0]}&b={_run_pks()[-1]}",
    "import a data set": lambda: f"/modeling/{SLUG}/import/",
    "new study from a data set": lambda: "/modeling/import/",
    "import in progress": lambda: _import_job_url("running"),
    "failed import": lambda: _import_job_url("failed"),
    "plans": lambda: f"/modeling/{SLUG}/plan/",
    "plan": lambda: f"/modeling/{SLUG}/plans/{_plan_pk()}/",
    "rating plan": lambda: f"/modeling/{SLUG}/plan/ratings/",
    "API tokens": lambda: "/tokens/",
    "API docs": lambda: "/api/docs/",
    "invalid link": lambda: f"/s/{SLUG}/p/not-a-token/listen/",
}


@pytest.mark.django_db(transaction=True)
def test_no_researcher_page_has_a_serious_accessibility_violation(page, login, seeded_demo):
    """Every page of PAGES in one signed-in session: one seeded demo, not one per page."""
    login("researcher", "demo-researcher")
    failures = {}
    for name, url in PAGES.items():
        response = page.goto(url())
        if response.status >= 500:
            failures[name] = [f"status {response.status}"]
            continue
        page.wait_for_load_state("networkidle")
        if violations := serious_violations(page):
            failures[name] = violations
    assert failures == {}, "\n".join(f"{name}: {'; '.join(v)}" for name, v in failures.items())
