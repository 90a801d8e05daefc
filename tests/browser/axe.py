"""axe-core in the browser tests: the accessibility violations a page must not have."""

from axe_playwright_python.sync_playwright import Axe

BLOCKING_IMPACTS = ("critical", "serious")
EVERY_IMPACT = ("critical", "serious", "moderate", "minor")
_AXE = Axe()  # reads axe.min.js (bundled with the package) once


def violations(page, context=None, *, impacts=EVERY_IMPACT) -> list[str]:
    """Run axe-core on the page (or a part of it) and describe each violation of those impacts."""
    results = _AXE.run(page, context=context)
    return [
        f"{violation['id']} ({violation['impact']}): {violation['help']} at "
        + ", ".join(" ".join(node["target"]) for node in violation["nodes"][:5])
        for violation in results.response["violations"]
        if violation["impact"] in impacts
    ]


def serious_violations(page, context=None) -> list[str]:
    """Run axe-core on the page (or a part of it) and describe each critical or serious violation."""
    return violations(page, context, impacts=BLOCKING_IMPACTS)
