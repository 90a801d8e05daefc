"""Suggestions in Chromium: accept by button, Enter and number, reject by Esc; what they save."""

import pytest

from annotator import services
from annotator.demo import demo_annotations, span_offsets
from annotator.models import Mention, SuggestionRejection
from tests.browser.axe import serious_violations
from tests.browser.test_annotator_comforts import wait_until
from tests.browser.test_annotator_page import select_text, wait_for_pending
from tests.factories import (
    TUBES_UTTERANCES,
    AnnotatorFactory,
    tubes_study,
)

pytestmark = pytest.mark.django_db(transaction=True)


@pytest.fixture
def study(transactional_db):
    return tubes_study(
        utterances=(*TUBES_UTTERANCES, "Then lift the tube onto the crate."),
        box_aliases="the crate",
    )


def suggestion(page, text):
    return page.locator(".mention.suggestion", has_text=text)


def bar_says(page, text):
    page.wait_for_function(
        "(text) => document.querySelector('#suggestion-bar').textContent.includes(text)", arg=text
    )


def go_to_next(page, text):
    """Press Enter on the suggestion the bar points out next; the keys then act on it."""
    bar_says(page, f"Next suggestion: “{text}”")
    page.keyboard.press("Enter")
    bar_says(page, f"Suggested: “{text}”")


def test_accept_by_button_enter_and_number_reject_by_esc(page, login, study):
    user = AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_function("document.querySelectorAll('.mention.suggestion').length === 4")
    # Pronouns are never offered.
    assert [el.inner_text() for el in page.locator(".mention.suggestion").all()] == [
        "the tube", "the box", "the tube", "the crate",
    ]  # fmt: skip
    assert not Mention.objects.exists()  # shown, not counted

    # A click opens the first one; its Accept button links it to the suggested object.
    suggestion(page, "the tube").first.click()
    bar = page.locator("#suggestion-bar")
    bar.wait_for(state="visible")
    assert "“the tube” → Tube" in bar.inner_text()
    # With suggestions and their bar shown the page has no serious accessibility problem.
    assert serious_violations(page) == []
    bar.get_by_role("button", name="Accept (Enter)").click()
    page.wait_for_selector("#save-status[data-state=saved]")
    first = Mention.objects.get()
    assert (first.text, first.suggested, [o.slug for o in first.objects_linked.all()]) == (
        "the tube", True, ["tube"],
    )  # fmt: skip

    # The next one is pointed out at once: Enter goes to it, Enter accepts it, T marks it as topic.
    assert "“the box” → Box" in bar.inner_text()
    go_to_next(page, "the box")
    page.keyboard.press("Enter")
    page.keyboard.press("t")
    page.wait_for_function("document.querySelectorAll('.mention.topic').length === 1")
    page.wait_for_selector("#save-status[data-state=saved]")
    box = Mention.objects.get(text="the box")
    assert box.suggested and box.is_topic

    # A number accepts it with that object instead; Esc rejects the last one.
    go_to_next(page, "the tube")
    page.keyboard.press("2")
    go_to_next(page, "the crate")
    page.keyboard.press("Escape")
    page.wait_for_selector("#suggestion-bar", state="hidden")
    page.wait_for_selector("#save-status[data-state=saved]")
    page.wait_for_function("document.querySelectorAll('.mention.suggestion').length === 0")
    third = Mention.objects.get(utterance__order=3)
    assert [o.slug for o in third.objects_linked.all()] == ["box"] and third.suggested
    # The badge may still say saved from the accepted ones before the rejection has left.
    assert wait_until(SuggestionRejection.objects.filter(annotator=user).exists, page)
    rejected = SuggestionRejection.objects.get(annotator=user)
    assert rejected.text == "the crate"

    # After a reload the rejected one stays hidden and the accepted ones are mentions.
    page.reload()
    page.wait_for_selector(".mention.topic")
    page.wait_for_timeout(300)
    assert page.locator(".mention.suggestion").count() == 0
    assert Mention.objects.filter(suggested=True).count() == 3


def test_the_setting_off_shows_no_suggestion(page, login, study):
    services.annotation_settings_update(
        study=study, max_topics=2, assignment_mode="everyone", suggestions=False
    )
    AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("#save-status[data-state=saved]")
    page.wait_for_timeout(300)
    assert page.locator(".mention.suggestion").count() == 0
    # Words selected by hand still make a mention, not marked as suggested.
    select_text(page, 1, "the tube")
    page.wait_for_function(
        "document.querySelector('#hint').textContent.includes('press a number key')"
    )
    page.keyboard.press("1")
    page.wait_for_selector("#save-status[data-state=saved]")
    assert not Mention.objects.get().suggested


KEYS = "1234567890"


def select_span(page, utterance_order, start, end):
    """Drag the mouse across text[start:end] of an utterance (mid-word for longer spans)."""
    paragraph = page.locator(".utterance-text").nth(utterance_order - 1)
    inset = 1 if end - start > 3 else 0
    points = page.evaluate(
        """([el, targets]) => {
          const walker = document.createTreeWalker(el, NodeFilter.SHOW_TEXT);
          const range = document.createRange();
          return targets.map((target) => {
            walker.currentNode = el;
            let offset = 0, node;
            while ((node = walker.nextNode())) {
              if (offset + node.length >= target) { range.setStart(node, target - offset); range.setEnd(node, target - offset); break; }
              offset += node.length;
            }
            const r = range.getClientRects()[0] || range.getBoundingClientRect();
            return [r.left, r.top + r.height / 2];
          });
        }""",
        [paragraph.element_handle(), [start + inset, end - inset]],
    )
    (x1, y1), (x2, y2) = points
    page.mouse.move(x1, y1)
    page.mouse.down()
    page.mouse.move(x2, y2, steps=5)
    page.mouse.up()


def annotate_like_the_demo(page, study, monologue, target, *, suggestions: bool) -> dict:
    """Make the target mentions on the page as a person would; count keys and pointer actions."""
    objects = {o.slug: o for o in study.scene_objects.all()}
    key_of = {o.slug: KEYS[o.order - 1] for o in objects.values()}
    counts = {"keys": 0, "pointer": 0, "accepted": 0, "by_hand": 0}
    page.goto(f"/annotate/{study.slug}/m/{monologue.slug}/")
    page.wait_for_selector("#save-status[data-state=saved]")

    def settle():
        page.wait_for_selector("#save-status[data-state=saved]")
        if suggestions:
            page.wait_for_selector("body[data-suggestions=ready]")

    settle()
    for utterance in monologue.utterances.order_by("order"):
        for mention in target.get(str(utterance.order), []):
            start, end = span_offsets(utterance.text, mention["text"], mention.get("occurrence", 1))
            wanted = mention["objects"]
            offered = page.locator(f'[data-suggestion="{utterance.id}:{start}:{end}"]')
            if suggestions and offered.count():
                classes = offered.first.get_attribute("class") or ""
                if "suggestion-next" in classes:
                    page.keyboard.press("Enter")  # goes to the suggestion pointed out
                    counts["keys"] += 1
                elif "suggestion-active" not in classes:
                    offered.first.click()
                    counts["pointer"] += 1
                labels = offered.first.get_attribute("title").removeprefix("Suggested: ")
                if labels.split(" + ") == [objects[slug].label for slug in wanted]:
                    page.keyboard.press("Enter")
                    counts["keys"] += 1
                    extra = []
                else:
                    page.keyboard.press(key_of[wanted[0]])
                    counts["keys"] += 1
                    extra = wanted[1:]
                counts["accepted"] += 1
            else:
                # The hint may still name the last span; cleared, it tells when this one is held.
                page.evaluate("document.querySelector('#hint').textContent = ''")
                select_span(page, utterance.order, start, end)
                counts["pointer"] += 1
                page.wait_for_function(
                    "document.querySelector('#hint').textContent.includes('press a number key')"
                )
                page.keyboard.press(key_of[wanted[0]])
                counts["keys"] += 1
                extra = wanted[1:]
                counts["by_hand"] += 1
            for slug in extra:
                page.keyboard.press(f"Shift+{key_of[slug]}")
                counts["keys"] += 1
            if mention.get("topic"):
                page.keyboard.press("t")
                counts["keys"] += 1
            settle()
    return counts


@pytest.fixture
def demo(transactional_db):
    from studies.bundles import study_import
    from studies.management.commands.seed_demo import DEMO_BUNDLE
    from studies.models import Study

    return study_import(directory=DEMO_BUNDLE, status=Study.LIVE)


def test_measure_keys_and_clicks_with_and_without_suggestions(page, login, demo, capsys):
    """Annotate the demo's four monologues as annotator1 did, once with and once without."""
    target = demo_annotations("ofai-tube")["annotator1"]
    totals = {}
    for name, enabled in (("with", True), ("without", False)):
        services.annotation_settings_update(
            study=demo, max_topics=2, assignment_mode="everyone", suggestions=enabled
        )
        AnnotatorFactory(username=f"ann-{name}")
        page.context.clear_cookies()
        login(f"ann-{name}")
        counts = {"keys": 0, "pointer": 0, "accepted": 0, "by_hand": 0}
        for monologue in demo.monologues.order_by("order"):
            found = annotate_like_the_demo(
                page, demo, monologue, target[monologue.slug], suggestions=enabled
            )
            counts = {k: counts[k] + found[k] for k in counts}
        totals[name] = counts
        # Both ways the saved work is annotator1's, mention for mention.
        made = sorted(
            (m.utterance.monologue.slug, m.utterance.order, m.text, m.is_topic)
            for m in Mention.objects.filter(annotator__username=f"ann-{name}")
        )
        assert len(made) == sum(len(v) for m in target.values() for v in m.values())
    with capsys.disabled():
        for name, counts in totals.items():
            print(
                f"\nsuggestions {name}: {counts['keys']} keys + {counts['pointer']} clicks/drags "
                f"= {counts['keys'] + counts['pointer']} actions "
                f"({counts['accepted']} mentions accepted, {counts['by_hand']} made by hand)"
            )
    assert totals["with"]["accepted"] > 0
    assert totals["without"]["accepted"] == 0
    # Going to a suggestion is an act of its own (a click, or Enter on the one pointed out), so
    # an accepted one costs two actions as a span by hand does, but no drag across the words.
    assert totals["with"]["pointer"] < totals["without"]["pointer"]
    assert (
        totals["with"]["keys"] + totals["with"]["pointer"]
        <= totals["without"]["keys"] + totals["without"]["pointer"]
    )
    assert (
        Mention.objects.filter(annotator__username="ann-with", suggested=True).count()
        == (totals["with"]["accepted"])
    )


def test_an_alias_set_in_the_builder_is_suggested_and_keys_alone_decide(page, login, study):
    from studies.models import SceneObject
    from tests.factories import ResearcherFactory

    SceneObject.objects.filter(slug="box").update(aliases="")
    ResearcherFactory(username="res")
    login("res")
    page.goto(f"/studies/{study.slug}/objects/")
    page.fill("[data-testid=aliases-box]", " the crate ,the bin ")
    page.locator("[data-testid=object-box]").get_by_role("button", name="Save").click()
    page.wait_for_selector("text=Object box saved.")
    assert page.input_value("[data-testid=aliases-box]") == "the crate, the bin"

    AnnotatorFactory(username="ann")
    page.context.clear_cookies()
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("body[data-suggestions=ready]")
    # Keyboard only: Tab to the third utterance goes to its first suggestion.
    page.locator(".utterance-text").nth(1).focus()
    page.keyboard.press("Tab")
    bar = page.locator("#suggestion-bar")
    bar.wait_for(state="visible")
    assert "“the tube” → Tube" in bar.inner_text()
    page.keyboard.press("Escape")
    go_to_next(page, "the crate")
    assert "“the crate” → Box" in bar.inner_text()
    assert "from the object's alias" in bar.inner_text()
    page.keyboard.press("Enter")
    page.wait_for_selector("#save-status[data-state=saved]")
    suggestion(page, "the crate").wait_for(state="detached")
    assert page.locator(".utterance-text").nth(2).locator(".mention", has_text="the crate").count()
    crate = Mention.objects.get()
    assert (crate.text, crate.suggested, [o.slug for o in crate.objects_linked.all()]) == (
        "the crate", True, ["box"],
    )  # fmt: skip
    assert SuggestionRejection.objects.get().text == "the tube"


def stored(user):
    """Return user's mentions as they are stored, with the rejections of suggestions made."""
    mentions = sorted(
        (
            m.utterance.order,
            m.start,
            m.end,
            m.text,
            sorted(o.slug for o in m.objects_linked.all()),
            m.is_topic,
            m.is_unsure,
            m.note,
            m.suggested,
        )
        for m in Mention.objects.filter(annotator=user)
    )
    return mentions, SuggestionRejection.objects.filter(annotator=user).count()


def settled(page):
    """Give a key's change time to leave, then wait until the page has saved everything."""
    page.wait_for_timeout(300)
    page.wait_for_selector("#save-status[data-state=saved]")


def test_a_number_key_links_the_annotators_own_words_never_the_suggestion_pointed_out(
    page, login, study
):
    user = AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_function("document.querySelectorAll('.mention.suggestion').length === 4")
    # "it" by hand, linked to the box; the bar then points out the next suggestion, "the box".
    select_text(page, 1, "it")
    wait_for_pending(page)
    page.keyboard.press("2")
    bar_says(page, "“the box” → Box")
    # A number key relinks "it", which is selected, and leaves the suggestion alone.
    page.keyboard.press("1")
    settled(page)
    assert stored(user) == ([(1, 22, 24, "it", ["tube"], False, False, "", False)], 0)
    # With nothing selected a number key and T change nothing, and the hint line says why.
    page.locator(".utterance-number").first.click()
    page.wait_for_selector(".mention.selected", state="detached")
    page.keyboard.press("2")
    # Read once: the hint line goes back to its default after a while, which a slow machine
    # can reach between two reads.
    hint = page.locator("#hint")
    said = hint.inner_text()
    assert said.startswith("Nothing is selected, so key 2 changed nothing")
    assert "Enter goes to the suggestion pointed out" in said
    page.keyboard.press("t")
    settled(page)
    assert stored(user) == ([(1, 22, 24, "it", ["tube"], False, False, "", False)], 0)
    # Going to the suggestion is the annotator's own act: Enter, then 2 links "the box" there.
    go_to_next(page, "the box")
    assert hint.inner_text().startswith("Suggested “the box” → Box: Enter accepts it")
    page.keyboard.press("2")
    page.keyboard.press("t")
    settled(page)
    assert stored(user)[0] == [
        (1, 22, 24, "it", ["tube"], False, False, "", False),
        (1, 28, 35, "the box", ["box"], True, False, "", True),
    ]
    # A click on an object does what its number key does: on the suggestion gone to, links it.
    go_to_next(page, "the tube")
    page.locator(".object-panel [data-object]").nth(1).click()
    settled(page)
    assert stored(user)[0][2] == (3, 10, 18, "the tube", ["box"], False, False, "", True)


# Every shortcut of the annotation page that could change a mention, in the order pressed: the
# help first (closing it gives the focus back), Escape last, as it also stops pointing out the
# next suggestion.
SHORTCUTS = [
    "?",
    "Escape",  # closes the help
    *"1239",
    "Shift+Digit1",
    "Shift+Digit2",
    *"tTuUnN",
    "Delete",
    "Backspace",
    "Control+z",
    "Control+Shift+z",
    "Control+y",
    "ArrowRight",
    "Shift+ArrowRight",
    "ArrowDown",
    "g",
    "g",
    "Escape",
]


def test_no_shortcut_changes_a_mention_the_annotator_did_not_select(page, login, study):
    from tests.annotator.factories import MentionFactory

    user = AnnotatorFactory(username="ann")
    third = study.monologues.get().utterances.get(order=3)
    other = MentionFactory(
        annotator=user,
        utterance=third,
        start=10,
        end=18,
        objects=[study.scene_objects.get(slug="tube")],
        note="the left one?",
    )
    assert other.text == "the tube"
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_function("document.querySelectorAll('.mention.suggestion').length === 3")
    before = stored(user)

    def press_every_shortcut(where):
        for key in SHORTCUTS:
            page.keyboard.press(key)
        settled(page)
        assert stored(user) == before, f"a shortcut changed a mention {where}"

    # Suggestions on offer, the other mention shown, nothing selected.
    press_every_shortcut("with nothing selected")
    # A suggestion pointed out as next: the first one rejected (Esc), the bar names the next.
    suggestion(page, "the tube").first.click()
    bar_says(page, "Suggested: “the tube”")
    page.keyboard.press("Escape")
    bar_says(page, "“the box”")
    settled(page)
    before = stored(user)
    assert before[1] == 1
    press_every_shortcut("with a suggestion pointed out")
    # A click on a word beside the underlines gives its utterance the focus, which the help
    # gives back when it closes: that goes to no suggestion.
    page.locator(".utterance-text").first.click(position={"x": 4, "y": 20})
    page.wait_for_function("document.activeElement.matches('.utterance-text')")
    press_every_shortcut("with the focus on an utterance")
    # The other mention's list item has the keyboard's focus, but is not selected.
    page.locator(".mention-item").first.focus()
    page.locator("#mention-tip").wait_for(state="visible")
    press_every_shortcut("with the focus on the other mention's list item")
    # The annotator's own selection takes the keys, and only it changes.
    select_text(page, 1, "it")
    wait_for_pending(page)
    page.keyboard.press("2")
    for key in ("1", "Shift+Digit2", "t", "u"):
        page.keyboard.press(key)
    settled(page)
    mentions, rejected = stored(user)
    assert (mentions, rejected) == (
        [(1, 22, 24, "it", ["box", "tube"], True, True, "", False), before[0][0]],
        1,
    )
    # Delete removes it; undo and redo take back and redo that, the annotator's last change.
    page.keyboard.press("Delete")
    settled(page)
    assert stored(user) == before
    page.keyboard.press("Control+z")
    settled(page)
    assert stored(user) == (mentions, rejected)
    page.keyboard.press("Control+Shift+z")
    settled(page)
    assert stored(user) == before
