"""Who may frame the participant pages: the MTurk worker sites, which show a HIT in a frame."""

from csp.decorators import csp_replace
from django.views.decorators.clickjacking import xframe_options_exempt

# Where MTurk shows an ExternalQuestion HIT, live and sandbox.
MTURK_WORKER_SITES = ["https://worker.mturk.com", "https://workersandbox.mturk.com"]

PARTICIPANT_POLICY = {
    "frame-ancestors": MTURK_WORKER_SITES,
    # A participant's last form leaves the app: the demographics answer redirects to the
    # study's own Prolific completion URL (any address its researcher set) and the finish
    # page posts the HIT to MTurk. form-action would block both, redirects included; these
    # pages ask for no password, and staff pages keep form-action 'self'.
    "form-action": None,
}


def participant_page(view):
    """Let the MTurk worker sites, and no other site, frame the view's pages."""
    # X-Frame-Options cannot name a site, so it is dropped; every browser that honours
    # frame-ancestors then ignores it anyway, and the policy says exactly who may frame.
    return xframe_options_exempt(csp_replace(PARTICIPANT_POLICY)(view))
