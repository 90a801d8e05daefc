"""The annotation page in Chromium: mention list, label tip, notes, hint line, next monologue."""

import pytest

from annotator import services
from annotator.models import Assignment, Mention, Submission
from tests.browser.axe import serious_violations, violations
from tests.browser.test_annotator_page import select_text, study, wait_for_pending
from tests.factories import AnnotatorFactory, MonologueFactory, ResearcherFactory, UtteranceFactory

__all__ = ["study"]  # the fixture, shared with the page's other tests

FIRST_HINT = "Select words with the mouse, then press an object's number key"


@pytest.fixture(autouse=True)
def _no_suggestions(study):
    """Show the page without suggestions: tests/browser/test_suggestions.py covers them."""
    from annotator.models import AnnotationSettings

    AnnotationSettings.objects.update_or_create(study=study, defaults={"suggestions": False})


def link(user, study, text, slug, *, order=1, topic=False):
    """Store a mention of text in utterance order of m1 linked to the object slug."""
    utterance = study.monologues.get(slug="m1").utterances.get(order=order)
    start = utterance.text.index(text)
    return services.mention_create(
        annotator=user,
        utterance=utterance,
        start=start,
        end=start + len(text),
        text=text,
        object_ids=[study.scene_objects.get(slug=slug).id],
        is_topic=topic,
    ).mention


def wait_saved(page):
    page.wait_for_function("document.querySelector('#save-status').dataset.state === 'saved'")


def wait_until(check, page, tries=200):
    """Poll the database (the badge says saved before a new change has left)."""
    for _ in range(tries):
        if check():
            return True
        page.wait_for_timeout(25)
    return check()


def open_page(page, login, username="ann", monologue="m1"):
    login(username)
    page.goto(f"/annotate/tubes/m/{monologue}/")
    page.wait_for_selector("#save-status[data-state=saved]")


@pytest.mark.django_db(transaction=True)
def test_a_mention_hidden_under_another_is_reached_through_the_list(page, login, study):
    user = AnnotatorFactory(username="ann")
    # Two mentions of the same words, one per object: the second is hidden under the first.
    on_top = link(user, study, "the tube", "tube")
    hidden = link(user, study, "the tube", "box")
    open_page(page, login)
    items = page.locator(".mention-list").first.locator(".mention-item")
    assert items.all_inner_texts() == ["“the tube” → Tube", "“the tube” → Box"]
    assert page.locator(".utterance-text .mention").count() == 1

    # Hovering the underline names every mention under it.
    page.hover(".utterance-text .mention")
    tip = page.locator("#mention-tip")
    tip.wait_for(state="visible")
    assert tip.inner_text().splitlines() == ["“the tube” → Tube", "“the tube” → Box"]
    page.mouse.move(5, 5)
    tip.wait_for(state="hidden")

    # By keyboard: Tab from the utterance to its list; focus shows the label at the underline.
    page.locator(".utterance-text").first.focus()
    page.keyboard.press("Tab")
    page.keyboard.press("Tab")
    assert page.evaluate("document.activeElement.dataset.mention") == str(hidden.id)
    tip.wait_for(state="visible")
    assert tip.inner_text() == "“the tube” → Box"
    page.keyboard.press("Enter")
    page.wait_for_selector(f".mention-item[data-mention='{hidden.id}'][aria-pressed=true]")
    assert page.inner_text("#hint").startswith("“the tube” → Box: a number key relinks it")
    page.keyboard.press("t")
    assert wait_until(lambda: Mention.objects.get(id=hidden.id).is_topic, page)
    assert not Mention.objects.get(id=on_top.id).is_topic
    # Focus stays on the item through the re-render, so the keyboard can go on.
    assert page.evaluate("document.activeElement.dataset.mention") == str(hidden.id)
    wait_saved(page)

    # By mouse: a click on the list selects the other one.
    items.first.click()
    page.wait_for_selector(f".mention-item[data-mention='{on_top.id}'][aria-pressed=true]")
    page.keyboard.press("Delete")
    assert wait_until(lambda: not Mention.objects.filter(id=on_top.id).exists(), page)
    assert items.all_inner_texts() == ["“the tube” → Box · topic"]


@pytest.mark.django_db(transaction=True)
def test_the_word_cursor_on_an_underline_shows_its_label(page, login, study):
    user = AnnotatorFactory(username="ann")
    link(user, study, "Take", "box")
    open_page(page, login)
    page.locator(".utterance-text").first.focus()
    page.keyboard.press("ArrowRight")  # the first word, "Take"
    tip = page.locator("#mention-tip")
    tip.wait_for(state="visible")
    assert tip.inner_text() == "“Take” → Box"
    page.keyboard.press("ArrowRight")  # "the": no mention under it
    tip.wait_for(state="hidden")


@pytest.mark.django_db(transaction=True)
def test_note_and_unsure_are_saved_kept_over_a_reload_and_reach_the_researcher(page, login, study):
    user = AnnotatorFactory(username="ann")
    mention = link(user, study, "it", "box", topic=True)
    open_page(page, login)
    page.locator(".mention-item").first.click()
    page.keyboard.press("u")
    assert wait_until(lambda: Mention.objects.get().is_unsure, page)
    page.keyboard.press("n")
    assert page.evaluate("document.activeElement.id") == "note-input"
    page.keyboard.type("or the tube? 1 2 t")  # keys typed into the note are not shortcuts
    page.keyboard.press("Enter")
    assert wait_until(lambda: Mention.objects.get().note == "or the tube? 1 2 t", page)
    assert page.evaluate("document.activeElement.dataset.mention") == str(mention.id)
    mention.refresh_from_db()
    assert mention.is_topic and [o.slug for o in mention.objects_linked.all()] == ["box"]
    wait_saved(page)

    page.reload()
    page.wait_for_selector("#save-status[data-state=saved]")
    item = page.locator(".mention-item").first
    assert item.inner_text() == "“it” → Box · topic · unsure · note"
    item.click()
    assert page.input_value("#note-input") == "or the tube? 1 2 t"
    assert page.is_checked("#unsure-input")

    # A note typed and left without Enter is saved when the page is left.
    page.fill("#note-input", "tube or box")
    page.reload()
    page.wait_for_selector("#save-status[data-state=saved]")
    assert wait_until(lambda: Mention.objects.get().note == "tube or box", page)
    # The checkbox, by keyboard, clears the flag.
    page.locator(".mention-item").first.click()
    page.focus("#unsure-input")
    page.keyboard.press("Space")
    assert wait_until(lambda: not Mention.objects.get().is_unsure, page)
    page.keyboard.press("Space")
    assert wait_until(lambda: Mention.objects.get().is_unsure, page)
    wait_saved(page)

    services.submission_submit(annotator=user, monologue=study.monologues.get(slug="m1"))
    ResearcherFactory(username="res")
    page.context.clear_cookies()
    login("res")
    page.goto("/annotate/tubes/agreement/?show=remarks")
    row = page.locator("tr[data-item='m1-1-box']")
    remark = row.locator("[data-annotator=ann] .item-remarks li")
    assert remark.inner_text() == "“it” → box unsure tube or box"
    assert remark.locator("q").inner_text() == "tube or box"
    with page.expect_download() as download:
        page.click("text=annotations.csv")
    with open(download.value.path(), encoding="utf-8") as downloaded:
        content = downloaded.read()
    assert content.splitlines()[0].endswith(",topic,unsure,note,suggested")
    assert content.splitlines()[1].endswith(",box,true,true,tube or box,false")


@pytest.mark.django_db(transaction=True)
def test_a_too_long_note_cannot_be_typed_and_the_servers_refusal_is_shown(page, login, study):
    user = AnnotatorFactory(username="ann")
    link(user, study, "it", "box")
    open_page(page, login)
    page.locator(".mention-item").first.click()
    page.fill("#note-input", "x" * 600)
    assert len(page.input_value("#note-input")) == 500  # the field stops at the limit
    # A page that sends more anyway (an old copy, a script) gets the server's message.
    page.evaluate("document.querySelector('#note-input').removeAttribute('maxlength')")
    page.fill("#note-input", "x" * 501)
    page.keyboard.press("Enter")
    page.wait_for_selector("#error-box:not([hidden])")
    assert page.inner_text("#error-box") == "A note may be at most 500 characters."
    wait_saved(page)
    assert Mention.objects.get().note == ""


@pytest.mark.django_db(transaction=True)
def test_the_hint_line_says_what_to_do_after_linking_undo_and_on_a_read_only_page(
    page, login, study
):
    user = AnnotatorFactory(username="ann")
    open_page(page, login)
    hint = page.locator("#hint")
    assert hint.inner_text().startswith(FIRST_HINT)
    select_text(page, 1, "the tube")
    wait_for_pending(page)
    assert hint.inner_text() == "“the tube”: press a number key or click an object."
    page.keyboard.press("1")
    page.wait_for_selector(".mention.selected")
    # After linking: the mention and what can be done with it, no longer the pending span.
    assert hint.inner_text().startswith("“the tube” → Tube: a number key relinks it")
    wait_saved(page)
    page.wait_for_function("!document.querySelector('#undo-button').disabled")
    page.keyboard.press("Control+z")
    page.wait_for_selector(".utterance-text .mention", state="detached")
    # After undo the mention is gone, and so is any word of it in the hint.
    page.wait_for_function(
        f"document.querySelector('#hint').textContent.startsWith({FIRST_HINT!r})"
    )
    wait_saved(page)
    assert Mention.objects.count() == 0
    select_text(page, 1, "the box")
    wait_for_pending(page)
    page.keyboard.press("Escape")
    assert hint.inner_text().startswith(FIRST_HINT)

    services.submission_submit(annotator=user, monologue=study.monologues.get(slug="m1"))
    page.reload()
    page.wait_for_selector("#readonly-notice:not([hidden])")
    assert hint.inner_text() == "Read-only: this monologue is submitted."
    select_text(page, 1, "the box")
    page.wait_for_timeout(400)  # what a selection would have changed, after its delay
    assert hint.inner_text() == "Read-only: this monologue is submitted."


@pytest.mark.django_db(transaction=True)
def test_next_monologue_after_submitting_and_the_end_of_the_list(page, login, study):
    second = MonologueFactory(study=study, slug="m2", title="Second monologue", order=2)
    UtteranceFactory(monologue=second, order=1, text="Put the box away.")
    user = AnnotatorFactory(username="ann")
    link(user, study, "the tube", "tube", topic=True)
    open_page(page, login)
    assert page.locator("#readonly-notice").is_hidden()
    page.click("#submit-button")
    page.locator("#submit-dialog").wait_for(state="visible")
    page.click("#submit-confirm")
    page.wait_for_selector("#readonly-notice:not([hidden])")
    assert Submission.objects.get(annotator=user).state == "submitted"
    next_link = page.locator("#next-link")
    assert next_link.inner_text() == "Next monologue: Second monologue"
    assert page.evaluate("document.activeElement.id") == "next-link"
    assert page.locator("#all-submitted").is_hidden()
    assert page.inner_text("#hint") == "Read-only: this monologue is submitted."
    page.keyboard.press("Enter")
    page.wait_for_url("**/annotate/tubes/m/m2/")
    page.wait_for_selector("#save-status[data-state=saved]")

    page.click("#submit-button")
    page.locator("#submit-dialog").wait_for(state="visible")
    page.click("#submit-confirm")
    page.wait_for_selector("#all-submitted:not([hidden])")
    assert page.locator("#next-monologue").is_hidden()
    assert "Every monologue assigned to you is submitted." in page.inner_text("#all-submitted")
    assert page.evaluate("document.activeElement.textContent") == "Back to your monologues"
    page.keyboard.press("Enter")
    page.wait_for_url("**/annotate/tubes/")
    assert page.locator("tr[data-monologue] .badge.ok").count() == 2


@pytest.mark.django_db(transaction=True)
def test_setup_page_shows_every_annotator_assigned_in_every_annotator_mode(page, login, study):
    for name in ("ann-a", "ann-b", "ann-c"):
        AnnotatorFactory(username=name)
    MonologueFactory(study=study, slug="m2", order=2)
    ResearcherFactory(username="res")
    login("res")
    page.goto("/annotate/tubes/manage/")
    assert page.locator(".matrix .assigned-every").count() == 6
    assert page.locator(".matrix input[type=checkbox]").count() == 0
    assert "Every annotator gets every monologue, as the table shows." in page.inner_text(
        "#everyone-note"
    )
    page.select_option("#id_assignment_mode", "explicit")
    page.click("text=Save settings")
    page.wait_for_selector(".matrix input[type=checkbox]")
    # The switch starts from what was true: every box ticked, nobody loses a monologue.
    assert page.locator(".matrix input[type=checkbox]:checked").count() == 6
    assert page.locator(".matrix .assigned-every").count() == 0
    assert page.locator("#everyone-note").count() == 0
    # Unticking one box and saving takes that one monologue away, and only that one.
    page.locator(".matrix tr", has_text="ann-b").locator("input[type=checkbox]").first.uncheck()
    page.click("text=Save assignments")
    page.wait_for_selector("text=5 assignment(s) saved.")
    assert page.locator(".matrix input[type=checkbox]:checked").count() == 5
    assert Assignment.objects.count() == 5
    assert not Assignment.objects.filter(annotator__username="ann-b", monologue__slug="m1").exists()


@pytest.mark.django_db(transaction=True)
def test_annotation_page_and_monologue_list_have_no_serious_axe_violation(page, login, study):
    user = AnnotatorFactory(username="ann")
    link(user, study, "the tube", "tube", topic=True)
    link(user, study, "the tube", "box")
    link(user, study, "it", "box", order=2)
    open_page(page, login)
    assert serious_violations(page) == []
    # With a mention selected (its note and flag shown) and the label tip out.
    page.locator(".mention-item").first.click()
    page.locator(".mention-item").nth(1).focus()
    page.locator("#mention-tip").wait_for(state="visible")
    page.locator("#mention-editor").wait_for(state="visible")
    assert serious_violations(page) == []
    page.click("#submit-button")
    page.locator("#submit-dialog").wait_for(state="visible")
    page.click("#submit-confirm")
    page.wait_for_selector("#readonly-notice:not([hidden])")
    assert serious_violations(page) == []
    # The list with a monologue of every state: submitted, in progress, not started.
    for order in (2, 3):
        monologue = MonologueFactory(study=study, slug=f"m{order}", order=order)
        UtteranceFactory(monologue=monologue, order=1, text="Look at it.")
    services.mention_create(
        annotator=user,
        utterance=study.monologues.get(slug="m2").utterances.get(),
        start=8,
        end=10,
        text="it",
        object_ids=[study.scene_objects.get(slug="box").id],
    )
    page.goto("/annotate/tubes/")
    page.wait_for_selector("tr[data-monologue]")
    assert page.locator(".badge").all_inner_texts() == ["Submitted", "In progress", "Not started"]
    assert serious_violations(page) == []
    # Not even a minor one: every column of the list has a header.
    assert violations(page, context=".progress-table") == []
