"""Who may frame the participant pages: the MTurk worker sites, which show a HIT in a frame."""

from csp.constants import SELF
from csp.decorators import csp_replace
from django.views.decorators.clickjacking import xframe_options_exempt

# Where MTurk shows an ExternalQuestion HIT, live and sandbox.
MTURK_WORKER_SITES = ["https://worker.mturk.com", "https://workersandbox.mturk.com"]
# Where the finish page's form sends a HIT back (survey.views.MTURK_SUBMIT), live and sandbox.
MTURK_SUBMIT_SITES = ["https://www.mturk.com", "https://workersandbox.mturk.com"]

PARTICIPANT_POLICY = {
    "frame-ancestors": MTURK_WORKER_SITES,
    "form-action": [SELF, *MTURK_SUBMIT_SITES],
}


def participant_page(view):
    """Let the MTurk worker sites, and no other site, frame the view's pages."""
    # X-Frame-Options cannot name a site, so it is dropped; every browser that honours
    # frame-ancestors then ignores it anyway, and the policy says exactly who may frame.
    return xframe_options_exempt(csp_replace(PARTICIPANT_POLICY)(view))
