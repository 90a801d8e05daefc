"""The annotation page in Chromium: select, link, topic, undo/redo, reload, submit."""

import pytest
from playwright.sync_api import expect

from annotator.models import Mention, Submission
from tests.browser.routes import FirstRequestHeld
from tests.factories import (
    AnnotatorFactory,
    MonologueFactory,
    UtteranceFactory,
    tubes_study,
)


@pytest.fixture
def study(transactional_db):
    return tubes_study(guidelines="# Guide\n\nUnderline **every** mention.")


def text_points(page, utterance_order, text):
    """Return the screen points where a drag across text inside an utterance starts and ends."""
    paragraph = page.locator(".utterance-text").nth(utterance_order - 1)
    return page.evaluate(
        """([el, needle]) => {
          const walker = document.createTreeWalker(el, NodeFilter.SHOW_TEXT);
          let offset = 0, node;
          const full = el.textContent, at = full.indexOf(needle);
          const range = document.createRange();
          const points = [];
          const inset = needle.length > 3 ? 1 : 0;
          for (const target of [at + inset, at + needle.length - inset]) {
            walker.currentNode = el; offset = 0;
            while ((node = walker.nextNode())) {
              if (offset + node.length >= target) { range.setStart(node, target - offset); range.setEnd(node, target - offset); break; }
              offset += node.length;
            }
            const r = range.getClientRects()[0] || range.getBoundingClientRect();
            points.push([r.left, r.top + r.height / 2]);
          }
          return points;
        }""",
        [paragraph.element_handle(), text],
    )


def select_text(page, utterance_order, text):
    """Drag the mouse across text inside an utterance (starting and ending mid-word)."""
    (x1, y1), (x2, y2) = text_points(page, utterance_order, text)
    page.mouse.move(x1, y1)
    page.mouse.down()
    page.mouse.move(x2, y2, steps=5)
    page.mouse.up()


def wait_for_pending(page):
    page.wait_for_function(
        "document.querySelector('#hint').textContent.includes('press a number key')"
    )


def mentions_stored(page, user, count):
    """Return user's mentions as (text, start, end) once count are stored (or after 5 s)."""
    for _ in range(200):
        stored = [
            (m.text, m.start, m.end)
            for m in Mention.objects.filter(annotator=user).order_by("start")
        ]
        if len(stored) >= count:
            break
        page.wait_for_timeout(25)
    return stored


@pytest.mark.django_db(transaction=True)
def test_select_link_topic_undo_redo_reload_submit(page, login, study):
    user = AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("#save-status[data-state=saved]")

    # Dragging from inside "the" to inside "tube" snaps to "the tube"; key 1 links Tube.
    select_text(page, 1, "the tube")
    wait_for_pending(page)
    page.keyboard.press("1")
    page.wait_for_selector(".mention.selected")
    page.wait_for_selector("#save-status[data-state=saved]")
    mention = Mention.objects.get(annotator=user)
    assert (mention.text, mention.start, mention.end) == ("the tube", 5, 13)
    assert page.locator("[data-count]").first.inner_text() == "1"

    page.keyboard.press("t")
    page.wait_for_selector(".mention.topic")
    page.wait_for_function("document.querySelector('#save-status').dataset.state === 'saved'")
    page.wait_for_function("!document.querySelector('#undo-button').disabled")
    assert Mention.objects.get().is_topic

    page.keyboard.press("Control+z")
    page.wait_for_selector(".mention.topic", state="detached")
    page.wait_for_selector("#save-status[data-state=saved]")
    assert not Mention.objects.get().is_topic
    page.keyboard.press("Control+Shift+z")
    page.wait_for_selector(".mention.topic")
    page.wait_for_selector("#save-status[data-state=saved]")
    assert Mention.objects.get().is_topic

    # A second mention in utterance 2, without a topic, for the submit warning.
    select_text(page, 2, "it")
    wait_for_pending(page)
    page.locator(".object-panel [data-object]").nth(1).click()
    page.wait_for_selector("#save-status[data-state=saved]")
    page.wait_for_function(
        "document.querySelectorAll('.utterance-text')[1].querySelector('.mention')"
    )
    assert Mention.objects.count() == 2

    page.reload()
    page.wait_for_selector(".mention.topic")
    assert page.locator(".utterance-text").nth(1).locator(".mention").inner_text() == "it"
    # Undo survives the reload: it removes the mention made last.
    page.keyboard.press("Control+z")
    page.wait_for_function(
        "document.querySelectorAll('.utterance-text')[1].querySelectorAll('.mention').length === 0"
    )
    page.wait_for_selector("#save-status[data-state=saved]")
    assert Mention.objects.count() == 1
    page.keyboard.press("Control+Shift+z")
    page.wait_for_function(
        "document.querySelectorAll('.utterance-text')[1].querySelectorAll('.mention').length === 1"
    )
    page.wait_for_selector("#save-status[data-state=saved]")

    page.click("#submit-button")
    dialog = page.locator("#submit-dialog")
    dialog.wait_for(state="visible")
    assert "Utterances with mentions but no topic" in dialog.inner_text()
    assert "2. Now close it." in dialog.inner_text()
    assert page.locator("#submit-confirm").inner_text() == "Submit anyway"
    page.click("#submit-confirm")
    page.wait_for_selector("#readonly-notice:not([hidden])")
    assert Submission.objects.get(annotator=user).state == "submitted"
    page.keyboard.press("Delete")
    assert Mention.objects.count() == 2


@pytest.mark.django_db(transaction=True)
def test_a_save_answered_during_a_drag_leaves_the_selection_where_it_began(page, login, study):
    """The page rebuilds the text when a save is answered, but not under the mouse's drag."""
    user = AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("#save-status[data-state=saved]")
    save = FirstRequestHeld(page, "**/api/annotator/mentions/")
    select_text(page, 1, "tube")
    wait_for_pending(page)
    page.keyboard.press("1")
    save.wait()

    # The next words are being dragged over when the first mention's save is answered.
    (x1, y1), (x2, y2) = text_points(page, 1, "the box")
    page.mouse.move(x1, y1)
    page.mouse.down()
    page.mouse.move((x1 + x2) / 2, y2, steps=3)
    save.release()
    expect(page.locator("#save-status")).to_have_attribute("data-state", "saved")
    page.mouse.move(x2, y2, steps=3)
    page.mouse.up()
    page.wait_for_function("document.querySelector('#hint').textContent.startsWith('“the box”')")
    page.keyboard.press("2")
    text = "Take the tube and put it in the box."
    expected = [("tube", 9, 13), ("the box", text.index("the box"), len(text) - 1)]
    assert mentions_stored(page, user, 2) == expected
    # After the drag the text is drawn from the server's answer: both mentions underlined.
    expect(page.locator(".utterance-text").first.locator(".mention")).to_have_text(
        ["tube", "the box"]
    )


@pytest.mark.django_db(transaction=True)
def test_offline_changes_queue_and_are_sent_when_back(page, login, study):
    AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("#save-status[data-state=saved]")
    page.route("**/api/annotator/**", lambda route: route.abort())
    select_text(page, 1, "the box")
    page.keyboard.press("2")
    # A failed send is retried before the page says it is offline; slow on a busy machine.
    page.wait_for_selector("#save-status[data-state=offline]", timeout=20_000)
    assert "waiting" in page.inner_text("#save-status")
    assert Mention.objects.count() == 0
    page.unroute("**/api/annotator/**")
    page.wait_for_selector("#save-status[data-state=saved]", timeout=15_000)
    assert Mention.objects.get().text == "the box"


@pytest.mark.django_db(transaction=True)
def test_help_overlay_and_guidelines_panel(page, login, study):
    AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.keyboard.press("?")
    page.wait_for_selector("#help-dialog[open]")
    page.keyboard.press("Escape")
    page.keyboard.press("g")
    panel = page.locator("#guidelines-panel")
    panel.wait_for(state="visible")
    assert "Underline every mention." in panel.inner_text()
    assert panel.locator("strong").inner_text() == "every"


@pytest.mark.django_db(transaction=True)
def test_disagreement_page_shows_two_annotators_spans(page, login, study):
    from annotator import services
    from tests.factories import ResearcherFactory

    u1 = study.monologues.get().utterances.get(order=1)
    tube = study.scene_objects.get(slug="tube")
    for username, (start, end) in (("ann-a", (5, 13)), ("ann-b", (22, 24))):
        user = AnnotatorFactory(username=username)
        services.mention_create(
            annotator=user,
            utterance=u1,
            start=start,
            end=end,
            text=u1.text[start:end],
            object_ids=[tube.id],
            is_topic=username == "ann-a",
        )
        services.submission_submit(annotator=user, monologue=study.monologues.get())
    ResearcherFactory(username="res")
    login("res")
    page.goto("/annotate/tubes/agreement/?object=tube")
    row = page.locator("tr[data-item='m1-1-tube']")
    assert row.locator("[data-annotator=ann-a] .seg-topic").inner_text() == "the tube"
    assert row.locator("[data-annotator=ann-b] .seg-linked").inner_text() == "it"
    row.locator("button[value=M]").click()
    page.wait_for_selector("tr[data-item='m1-1-tube'] button[value=M][aria-pressed=true]")


@pytest.mark.django_db(transaction=True)
def test_scene_click_second_object_and_cross_highlight(page, login, study):
    AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("#save-status[data-state=saved]")
    assert page.locator(".object.unmentioned").count() == 2
    select_text(page, 1, "the tube")
    wait_for_pending(page)
    page.locator(".scene polygon[data-object]").first.click()
    page.wait_for_selector(".mention.selected")
    page.wait_for_selector("#save-status[data-state=saved]")
    # Shift+2 adds the box: two objects, two stacked underline bands.
    page.keyboard.press("Shift+Digit2")
    page.wait_for_function(
        "getComputedStyle(document.querySelector('.mention')).backgroundImage.split('linear-gradient').length === 3"
    )
    page.wait_for_selector("#save-status[data-state=saved]")
    assert sorted(Mention.objects.get().objects_linked.values_list("slug", flat=True)) == [
        "box",
        "tube",
    ]
    assert page.locator(".object.unmentioned").count() == 0
    page.hover(".mention")
    page.wait_for_selector(".scene polygon.hot")
    assert page.locator(".scene polygon.hot").count() == 2
    page.mouse.move(5, 5)
    page.locator(".object-panel [data-object]").nth(1).hover()
    page.wait_for_selector(".mention.hot")


@pytest.mark.django_db(transaction=True)
def test_keyboard_selection_by_words(page, login, study):
    AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("#save-status[data-state=saved]")
    page.locator(".utterance-text").first.focus()
    for key in ("ArrowRight", "ArrowRight", "ArrowRight", "ArrowRight", "ArrowRight", "ArrowRight"):
        page.keyboard.press(key)  # Take the tube and put it -> "it"
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("Shift+ArrowRight")  # "put it"
    page.wait_for_function("document.querySelector('.mention.pending')?.textContent === 'put it'")
    page.keyboard.press("2")
    page.wait_for_selector("#save-status[data-state=saved]")
    page.wait_for_selector(".mention.selected")
    assert Mention.objects.get().text == "put it"


EMOJI_TEXT = "Take the 👍🏽 tube e\u0301 and then the box"


@pytest.mark.django_db(transaction=True)
def test_spans_after_an_emoji_and_a_combining_mark_are_stored_in_code_points(page, login, study):
    """The page counts UTF-16 code units (👍🏽 is four), the server code points (two)."""
    monologue = MonologueFactory(study=study, slug="m2", title="Emoji", order=2)
    UtteranceFactory(monologue=monologue, order=1, text=EMOJI_TEXT)
    user = AnnotatorFactory(username="ann")
    login("ann")
    page.goto("/annotate/tubes/m/m2/")
    page.wait_for_selector("#save-status[data-state=saved]")

    def span(text):
        start = EMOJI_TEXT.index(text)
        return (text, start, start + len(text))

    # The badge already says "saved" before a new change leaves: wait for the rows themselves.
    # With the mouse, the word after the emoji.
    select_text(page, 1, "tube")
    wait_for_pending(page)
    page.keyboard.press("1")
    assert mentions_stored(page, user, 1) == [span("tube")] == [("tube", 12, 16)]

    # With the keyboard, word by word: Take, the, tube, then é, e and its combining accent.
    page.locator(".utterance-text").first.focus()
    for _ in range(4):
        page.keyboard.press("ArrowRight")
    page.wait_for_function("document.querySelector('#hint').textContent.startsWith('“e\u0301”')")
    page.keyboard.press("2")
    assert mentions_stored(page, user, 2) == [span("tube"), span("e\u0301")]

    select_text(page, 1, "the box")
    wait_for_pending(page)
    page.keyboard.press("2")
    assert mentions_stored(page, user, 3) == [span("tube"), span("e\u0301"), span("the box")]
    assert page.locator("#error-box").is_hidden()

    # The server's offsets come back to the page's units: the same words are underlined.
    page.reload()
    page.wait_for_selector("#save-status[data-state=saved]")
    underlined = page.locator(".utterance-text .mention").all_inner_texts()
    assert underlined == ["tube", "e\u0301", "the box"]
    assert page.locator(".utterance-text").first.inner_text() == EMOJI_TEXT


@pytest.mark.django_db(transaction=True)
def test_the_offset_conversions_are_inverse_at_every_character_boundary(page, study):
    """offsets.js in Chromium: code points to UTF-16 units and back, for every boundary."""
    page.goto("/accounts/login/")
    result = page.evaluate(
        """async (text) => {
          const { toCodePoints, toUnits } = await import("/static/annotator/offsets.js");
          const points = Array.from(text);
          const rows = [];
          for (let p = 0; p <= points.length; p += 1) {
            const units = toUnits(text, p);
            rows.push([p, units, toCodePoints(text, units), points.slice(0, p).join("").length]);
          }
          return rows;
        }""",
        EMOJI_TEXT,
    )
    assert len(result) == len(EMOJI_TEXT) + 1
    for points, units, back, expected_units in result:
        assert back == points and units == expected_units
        assert units == len(EMOJI_TEXT[:points].encode("utf-16-le")) // 2


def word_box(page, utterance_order, word):
    """Return where a word of an utterance is on the screen: left, top, width, height."""
    return page.evaluate(
        """([el, word]) => {
          const at = el.textContent.indexOf(word);
          const walker = document.createTreeWalker(el, NodeFilter.SHOW_TEXT);
          let offset = 0, node;
          while ((node = walker.nextNode())) {
            if (offset + node.length > at) break;
            offset += node.length;
          }
          const range = document.createRange();
          range.setStart(node, at - offset);
          range.setEnd(node, at - offset + word.length);
          const r = range.getBoundingClientRect();
          return [r.left, r.top, r.width, r.height].map((v) => Math.round(v * 10) / 10);
        }""",
        [page.locator(".utterance-text").nth(utterance_order - 1).element_handle(), word],
    )


@pytest.mark.django_db(transaction=True)
@pytest.mark.parametrize(("width", "height"), [(1366, 768), (390, 844)])
def test_selecting_and_deselecting_never_moves_the_text(page, login, study, width, height):
    """Nothing the page opens or closes (note row, suggestion bar, hint, error) moves the words."""
    from annotator import services

    page.set_viewport_size({"width": width, "height": height})
    user = AnnotatorFactory(username="ann")
    u1, u2 = study.monologues.get().utterances.order_by("order")
    tube, box = study.scene_objects.order_by("order")
    for utterance, text, scene_object in ((u1, "the tube", tube), (u2, "it", box)):
        start = utterance.text.index(text)
        services.mention_create(
            annotator=user,
            utterance=utterance,
            start=start,
            end=start + len(text),
            text=text,
            object_ids=[scene_object.id],
        )
    login("ann")
    page.goto("/annotate/tubes/m/m1/")
    page.wait_for_selector("body[data-suggestions=ready]")
    page.wait_for_selector(".mention.suggestion")
    watched = [(1, "the box"), (2, "close")]

    def where():
        return [word_box(page, order, word) for order, word in watched]

    before = where()
    # Clicking an underline selects it and opens its note row.
    page.locator(".utterance-text").first.locator(".mention", has_text="the tube").click()
    page.locator("#mention-editor").wait_for(state="visible")
    assert where() == before
    # A double-click on a word of the next utterance: its first click closes the row, and its
    # second still lands on that word, which the double-click selects.
    x, y, w, h = word_box(page, 2, "close")
    page.mouse.dblclick(x + w / 2, y + h / 2)
    page.wait_for_function("document.querySelector('#hint').textContent.startsWith('“close”')")
    assert page.locator("#mention-editor").is_hidden()
    assert where() == before
    page.keyboard.press("Escape")
    page.wait_for_selector(".mention.pending", state="detached")
    assert where() == before
    page.locator(".mention-item", has_text="“it”").click()
    page.wait_for_function("document.querySelector('#editor-title').textContent.includes('“it”')")
    assert where() == before
    page.locator(".mention.suggestion", has_text="the box").click()
    page.locator("#suggestion-bar").wait_for(state="visible")
    page.locator("#mention-editor").wait_for(state="hidden")
    assert where() == before
    page.keyboard.press("Escape")  # rejects it: the bar points out nothing more
    page.locator("#suggestion-bar").wait_for(state="hidden")
    assert where() == before
    # An error shows over the hint line, in its place: "tube and" half overlaps "the tube".
    page.locator(".utterance-text").first.focus()
    for key in ("ArrowRight", "ArrowRight", "ArrowRight", "Shift+ArrowRight"):
        page.keyboard.press(key)
    page.wait_for_function("document.querySelector('#hint').textContent.startsWith('“tube and”')")
    page.keyboard.press("1")
    page.locator("#error-box").wait_for(state="visible")
    assert where() == before
