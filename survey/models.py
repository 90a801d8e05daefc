"""The listening survey's data: settings, condition cells, participants, answers and events."""

from django.conf import settings
from django.db import models
from django.db.models import F, Q
from django.utils import timezone

from modeling.engine.forms import FORMS
from modeling.engine.wording import FORM_PLACEHOLDER
from studies.models import Monologue, SceneObject, Study
from studies.prefixes import PREFIX_FOLDER

PROLIFIC_COMPLETE_URL = "https://app.prolific.com/submissions/complete"


class Question(models.TextChoices):
    Q1 = "q1", "Q1 (it)"
    Q2 = "q2", "Q2 (that)"


class QuestionOrder(models.TextChoices):
    Q1_FIRST = "q1-first", "Q1 first"
    Q2_FIRST = "q2-first", "Q2 first"


class SurveyItems(models.TextChoices):
    STATUS = "status", "Status questions (Q1 and Q2)"
    RATING = "rating", "Naturalness rating only"
    BOTH = "both", "Status questions, then the naturalness rating"


class RatingSource(models.TextChoices):
    """Where a continuation's form comes from: a form model of a run, or the speaker."""

    RFS_TREE = "rfs_tree", "Decision tree (rfs_tree)"
    RFS_GH = "rfs_gh", "Givenness Hierarchy rule (rfs_gh)"
    RFS_MAJORITY = "rfs_majority", "Most common form (rfs_majority)"
    RFS_INDEFINITE = "rfs_indefinite", "Always indefinite (rfs_indefinite)"
    HUMAN = "human", "The speaker's own form (human)"


RATING_MIN, RATING_MAX = 1, 7


class ExclusionGroup(models.Model):
    name = models.CharField(max_length=100, unique=True)
    description = models.TextField(blank=True)

    class Meta:
        ordering = ["name"]

    def __str__(self) -> str:
        return self.name


class HeadphoneScreen(models.TextChoices):
    OFF = "off", "Off"
    ANTIPHASE = "antiphase", "Antiphase test (which tone was quietest)"
    HUGGINS = "huggins", "Huggins-pitch test (which noise held a beep)"
    BOTH = "both", "Both: antiphase, then Huggins pitch"


class Screen(models.TextChoices):
    """The sounds of the headphone screening: the calibration sound and the two screens' trials."""

    CALIBRATION = "calibration", "Calibration"
    ANTIPHASE = "antiphase", "Antiphase test"
    HUGGINS = "huggins", "Huggins-pitch test"


# The screens a setting runs, in the order they are taken.
SCREENS_OF = {
    HeadphoneScreen.OFF: (),
    HeadphoneScreen.ANTIPHASE: (Screen.ANTIPHASE,),
    HeadphoneScreen.HUGGINS: (Screen.HUGGINS,),
    HeadphoneScreen.BOTH: (Screen.ANTIPHASE, Screen.HUGGINS),
}
MAX_SCREEN_TRIALS = 12


class SurveySettings(models.Model):
    class ScreenFail(models.TextChoices):
        SCREEN_OUT = "screen-out", "Screened out (Prolific's screen-out code)"
        EXCLUDED_PAID = "excluded-paid", "Excluded but paid (the excluded code)"

    class Replay(models.TextChoices):
        NONE = "none", "No replay"
        ONCE = "once", "One replay"
        UNLIMITED = "unlimited", "Unlimited replays"

    class MTurkMode(models.TextChoices):
        SANDBOX = "sandbox", "Sandbox (workersandbox.mturk.com)"
        LIVE = "live", "Live (www.mturk.com)"

    study = models.OneToOneField(Study, on_delete=models.CASCADE, related_name="survey_settings")
    target_per_cell = models.PositiveIntegerField(
        default=10, help_text="Valid completions wanted in every condition cell."
    )
    reservation_minutes = models.PositiveIntegerField(
        default=30, help_text="How long an assigned cell stays reserved for a participant."
    )
    memorise_seconds = models.PositiveIntegerField(
        default=15, help_text="Minimum time the labelled scene is shown."
    )
    replay_policy = models.CharField(max_length=10, choices=Replay.choices, default=Replay.NONE)
    audio_check = models.BooleanField(
        default=False, help_text="Ask participants to recognise a spoken word before assignment."
    )
    headphone_screen = models.CharField(
        max_length=10,
        choices=HeadphoneScreen.choices,
        default=HeadphoneScreen.OFF,
        help_text="A level calibration, then the headphone test(s), before any cell is assigned.",
    )
    screen_trials = models.PositiveIntegerField(
        default=6, help_text=f"Trials per headphone test (1 to {MAX_SCREEN_TRIALS})."
    )
    screen_pass_mark = models.PositiveIntegerField(
        default=5, help_text="Correct answers a participant needs in each test to pass it."
    )
    screen_fail = models.CharField(
        max_length=15,
        choices=ScreenFail.choices,
        default=ScreenFail.SCREEN_OUT,
        help_text="What happens to a participant who fails a headphone test: either way they "
        "leave before the study proper and are never counted.",
    )
    none_option = models.BooleanField(
        default=False, help_text='Offer "none of these" in Q1 and Q2.'
    )
    counterbalance_order = models.BooleanField(
        default=False,
        help_text="Balance the question order as part of the cell (else drawn per participant).",
    )
    prolific_completion_url = models.URLField(
        default=PROLIFIC_COMPLETE_URL,
        blank=True,
        help_text="Empty: the study takes no Prolific participants.",
    )
    prolific_code_valid = models.CharField(max_length=40, blank=True)
    prolific_code_excluded = models.CharField(
        max_length=40, blank=True, help_text="Given to participants who failed the attention check."
    )
    prolific_code_technical = models.CharField(
        max_length=40,
        blank=True,
        help_text="Given to participants whose audio could not be played (a technical problem).",
    )
    prolific_code_screened_out = models.CharField(
        max_length=40,
        blank=True,
        help_text="Given to participants who failed the headphone test (a screen-out).",
    )
    mturk_mode = models.CharField(
        max_length=10, choices=MTurkMode.choices, default=MTurkMode.SANDBOX
    )
    items = models.CharField(
        max_length=10,
        choices=SurveyItems.choices,
        default=SurveyItems.STATUS,
        help_text="What participants answer after the prefix: the status questions, the "
        "naturalness rating of a continuation, or both.",
    )
    rating_sources = models.JSONField(
        default=list,
        blank=True,
        help_text="The form sources the rating compares, one per participant per cell.",
    )
    exclusion_group = models.ForeignKey(
        ExclusionGroup,
        null=True,
        blank=True,
        on_delete=models.SET_NULL,
        related_name="settings",
        help_text="A worker who took part in any study of the group is refused.",
    )
    pseudonymise_after_days = models.PositiveIntegerField(
        null=True,
        blank=True,
        help_text="Replace participants' platform ids with random tokens this many days after "
        "they entered (empty: keep them).",
    )

    class Meta:
        verbose_name = "survey settings"
        verbose_name_plural = "survey settings"
        constraints = [
            models.CheckConstraint(
                condition=Q(target_per_cell__gte=1),
                name="survey_target_at_least_1",
                violation_error_message="The target per cell must be at least 1.",
            ),
            models.CheckConstraint(
                condition=Q(reservation_minutes__gte=1),
                name="survey_reservation_at_least_1",
                violation_error_message="A reservation must last at least 1 minute.",
            ),
            models.CheckConstraint(
                condition=Q(pseudonymise_after_days__isnull=True)
                | Q(pseudonymise_after_days__gte=1),
                name="survey_pseudonymise_after_at_least_1_day",
                violation_error_message="Platform ids are kept at least 1 day.",
            ),
            models.CheckConstraint(
                condition=Q(screen_trials__gte=1, screen_trials__lte=MAX_SCREEN_TRIALS),
                name="survey_screen_trials_1_to_max",
                violation_error_message=f"A headphone test has 1 to {MAX_SCREEN_TRIALS} trials.",
            ),
            models.CheckConstraint(
                condition=Q(screen_pass_mark__gte=1, screen_pass_mark__lte=F("screen_trials")),
                name="survey_screen_pass_mark_within_trials",
                violation_error_message="The pass mark must be between 1 and the trials.",
            ),
        ]

    def __str__(self) -> str:
        return f"Survey settings of {self.study}"


def cell_media_upload_to(instance: "Cell", filename: str) -> str:
    return f"{PREFIX_FOLDER}/{instance.study.slug}/{filename}"


class Cell(models.Model):
    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="survey_cells")
    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="survey_cells")
    prefix = models.PositiveIntegerField(
        help_text="Steps 1..prefix are played: utterances, unless probe points cut inside them."
    )
    question_order = models.CharField(
        max_length=10,
        choices=QuestionOrder.choices,
        blank=True,
        help_text="Empty when the question order is not part of the cell.",
    )
    active = models.BooleanField(default=True)
    audio_seconds = models.FloatField(
        default=0.0, help_text="Total duration of the prefix's audio (0 when unknown)."
    )
    # Cut from the monologue's one recording where it has one: the participant is handed
    # this file, which ends where the prefix ends, never the recording itself.
    media = models.FileField(
        upload_to=cell_media_upload_to,
        blank=True,
        help_text="The prefix's own rendition, made once from the recording and kept.",
    )
    media_key = models.CharField(
        max_length=64,
        blank=True,
        help_text="What the rendition was cut from (recording and end), to remake it on a change.",
    )

    class Meta:
        ordering = ["study", "monologue__order", "prefix", "question_order"]
        constraints = [
            models.UniqueConstraint(
                fields=["study", "monologue", "prefix", "question_order"], name="cell_unique"
            ),
            models.CheckConstraint(condition=Q(prefix__gte=1), name="cell_prefix_from_1"),
        ]

    def __str__(self) -> str:
        order = f" {self.question_order}" if self.question_order else ""
        return f"{self.monologue.slug} prefix {self.prefix}{order}"


class State(models.TextChoices):
    CONSENT = "consent", "Consent"
    AUDIO_CHECK = "audio_check", "Audio check"
    CALIBRATION = "calibration", "Level calibration"
    SCREEN_ANTIPHASE = "screen_antiphase", "Headphone test (antiphase)"
    SCREEN_HUGGINS = "screen_huggins", "Headphone test (Huggins pitch)"
    MEMORISE = "memorise", "Memorise"
    LISTEN = "listen", "Listen"
    QUESTIONS = "questions", "Questions"
    RATING = "rating", "Rating"
    ATTENTION = "attention", "Attention check"
    DEMOGRAPHICS = "demographics", "Demographics"
    COMPLETED = "completed", "Completed"
    TECHNICAL_PROBLEM = "technical_problem", "Technical problem"
    SCREENED_OUT = "screened_out", "Failed the headphone test"


class ConsentVersion(models.Model):
    """One wording of a study's consent text, kept as participants agreed to it."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="consent_versions")
    version = models.PositiveIntegerField(help_text="1 for the first wording agreed to, and so on.")
    text = models.TextField()
    sha256 = models.CharField(max_length=64, help_text="SHA-256 of the text (UTF-8), in hex.")
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["study", "version"]
        constraints = [
            models.UniqueConstraint(fields=["study", "version"], name="consent_version_once"),
            models.UniqueConstraint(fields=["study", "sha256"], name="consent_text_once"),
            models.CheckConstraint(condition=Q(version__gte=1), name="consent_version_from_1"),
        ]

    def __str__(self) -> str:
        return f"{self.study.slug} consent v{self.version}"


# The headphone screens' steps, by screen.
SCREEN_STATES = {Screen.ANTIPHASE: State.SCREEN_ANTIPHASE, Screen.HUGGINS: State.SCREEN_HUGGINS}
# Before a cell is assigned: nobody at these steps holds or fills a place.
UNASSIGNED_STATES = (
    State.CONSENT,
    State.AUDIO_CHECK,
    State.CALIBRATION,
    State.SCREEN_ANTIPHASE,
    State.SCREEN_HUGGINS,
)
# The participation is over: the participant holds no reservation and has nothing left to do.
FINISHED_STATES = (State.COMPLETED, State.TECHNICAL_PROBLEM, State.SCREENED_OUT)


class Participant(models.Model):
    class Platform(models.TextChoices):
        PROLIFIC = "prolific", "Prolific"
        MTURK = "mturk", "MTurk"
        DIRECT = "direct", "Direct link"

    class Gender(models.TextChoices):
        FEMALE = "female", "Female"
        MALE = "male", "Male"
        NON_BINARY = "non-binary", "Non-binary"
        SELF_DESCRIBED = "self-described", "Self-described"
        UNDISCLOSED = "undisclosed", "Prefer not to say"

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="survey_participants")
    token = models.CharField(max_length=43, unique=True)
    platform = models.CharField(max_length=10, choices=Platform.choices)
    worker_id = models.CharField(
        max_length=100, blank=True, help_text="Prolific PID or MTurk workerId."
    )
    platform_study_id = models.CharField(max_length=100, blank=True)
    platform_session_id = models.CharField(max_length=100, blank=True)
    assignment_id = models.CharField(max_length=100, blank=True)
    hit_id = models.CharField(max_length=100, blank=True)
    turk_submit_to = models.CharField(max_length=300, blank=True)
    state = models.CharField(max_length=20, choices=State.choices, default=State.CONSENT)
    cell = models.ForeignKey(
        Cell, null=True, blank=True, on_delete=models.PROTECT, related_name="participants"
    )
    question_order = models.CharField(max_length=10, choices=QuestionOrder.choices, blank=True)
    rating_source = models.CharField(
        max_length=20,
        choices=RatingSource.choices,
        blank=True,
        help_text="The form source of the continuation this participant rates (empty: none).",
    )
    reserved_until = models.DateTimeField(null=True, blank=True)
    audio_check_word = models.CharField(max_length=20, blank=True)
    audio_check_attempts = models.PositiveIntegerField(default=0)
    headphone_screen = models.CharField(
        max_length=10,
        choices=HeadphoneScreen.choices,
        default=HeadphoneScreen.OFF,
        help_text="The headphone screening the participant was given at consent.",
    )
    attention_passed = models.BooleanField(null=True, blank=True)
    is_test = models.BooleanField(
        default=False, help_text="A researcher's test run: never counted."
    )
    is_simulated = models.BooleanField(default=False)
    is_imported = models.BooleanField(default=False)
    completion_code = models.CharField(max_length=20, null=True, blank=True, unique=True)
    prolific_code = models.CharField(
        max_length=40,
        blank=True,
        help_text="The study's Prolific completion code this participant was sent back with.",
    )
    age = models.PositiveIntegerField(null=True, blank=True)
    gender = models.CharField(max_length=20, choices=Gender.choices, blank=True)
    native_language = models.CharField(max_length=100, blank=True)
    step_times = models.JSONField(
        default=dict, blank=True, help_text="When each step was entered (ISO 8601, server time)."
    )
    created_at = models.DateTimeField(auto_now_add=True)
    consent_at = models.DateTimeField(null=True, blank=True)
    consent_version = models.ForeignKey(
        ConsentVersion,
        null=True,
        blank=True,
        # A wording is kept while anyone agreed to it; a study deleted takes both along.
        on_delete=models.RESTRICT,
        related_name="participants",
        help_text="The consent text the participant agreed to.",
    )
    pseudonymised_at = models.DateTimeField(
        null=True, blank=True, help_text="When the platform ids were replaced with random tokens."
    )
    step_started_at = models.DateTimeField(null=True, blank=True)
    completed_at = models.DateTimeField(null=True, blank=True)
    last_seen_at = models.DateTimeField(auto_now=True)

    class Meta:
        ordering = ["created_at", "pk"]
        constraints = [
            models.UniqueConstraint(
                fields=["study", "platform", "worker_id"],
                condition=~Q(worker_id=""),
                name="participant_worker_once_per_study",
            ),
            models.CheckConstraint(
                condition=Q(age__isnull=True) | Q(age__gte=18, age__lte=100),
                name="participant_age_18_to_100",
            ),
            models.CheckConstraint(
                # A technical problem at the sound check ends a participation never assigned.
                condition=Q(state__in=[s.value for s in UNASSIGNED_STATES])
                | Q(state__in=[State.TECHNICAL_PROBLEM, State.SCREENED_OUT])
                | Q(cell__isnull=False),
                name="participant_assigned_after_consent",
            ),
            models.CheckConstraint(
                condition=~Q(state=State.COMPLETED)
                | (Q(completion_code__isnull=False) & Q(attention_passed__isnull=False)),
                name="participant_completed_has_code",
            ),
            models.CheckConstraint(
                condition=~Q(state=State.TECHNICAL_PROBLEM) | Q(completion_code__isnull=False),
                name="participant_technical_problem_has_code",
            ),
            models.CheckConstraint(
                # Screened out before any cell: the participant holds and fills no place.
                condition=~Q(state=State.SCREENED_OUT)
                | (Q(completion_code__isnull=False) & Q(cell__isnull=True)),
                name="participant_screened_out_has_code_no_cell",
            ),
        ]
        indexes = [models.Index(fields=["study", "state"]), models.Index(fields=["worker_id"])]

    def __str__(self) -> str:
        return f"{self.study.slug} participant {self.pk}"


class Answer(models.Model):
    participant = models.ForeignKey(Participant, on_delete=models.CASCADE, related_name="answers")
    question = models.CharField(max_length=2, choices=Question.choices)
    chosen = models.JSONField(help_text="Slugs of the chosen objects (empty for none of these).")
    none_chosen = models.BooleanField(default=False)
    answered_at = models.DateTimeField()
    seconds_taken = models.FloatField(null=True, blank=True)

    class Meta:
        ordering = ["participant", "question"]
        constraints = [
            models.UniqueConstraint(
                fields=["participant", "question"], name="answer_once_per_question"
            ),
        ]

    def __str__(self) -> str:
        return f"{self.participant} {self.question}"


class ScreenStimulus(models.Model):
    """One stored sound of a study's headphone screening: the calibration sound or a trial."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="screen_stimuli")
    screen = models.CharField(max_length=12, choices=Screen.choices)
    index = models.PositiveIntegerField()
    answer = models.PositiveIntegerField(
        default=0, help_text="The interval (1-3) that answers the trial; 0 for calibration."
    )
    # A random name: neither the file nor its URL tells the answer.
    audio = models.FileField(upload_to="screens/", max_length=200)
    seconds = models.FloatField()
    created_at = models.DateTimeField(auto_now_add=True)

    class Meta:
        ordering = ["study", "screen", "index"]
        constraints = [
            models.UniqueConstraint(
                fields=["study", "screen", "index"], name="screen_stimulus_unique"
            ),
            models.CheckConstraint(
                condition=(Q(screen=Screen.CALIBRATION) & Q(answer=0, index=0))
                | (~Q(screen=Screen.CALIBRATION) & Q(answer__gte=1, answer__lte=3)),
                name="screen_stimulus_answer_1_to_3",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.study.slug} {self.screen} {self.index}"


class ScreenTrial(models.Model):
    """One trial of a participant's headphone test, in their order, and the answer given."""

    participant = models.ForeignKey(
        Participant, on_delete=models.CASCADE, related_name="screen_trials"
    )
    screen = models.CharField(max_length=12, choices=Screen.choices)
    position = models.PositiveIntegerField(help_text="1 for the first trial the participant hears.")
    stimulus = models.ForeignKey(ScreenStimulus, on_delete=models.PROTECT, related_name="trials")
    answer = models.PositiveIntegerField(null=True, blank=True)
    correct = models.BooleanField(null=True, blank=True)
    answered_at = models.DateTimeField(null=True, blank=True)
    seconds_taken = models.FloatField(
        null=True, blank=True, help_text="From the trial's start to its answer."
    )

    class Meta:
        ordering = ["participant", "screen", "position"]
        constraints = [
            models.UniqueConstraint(
                fields=["participant", "screen", "position"], name="screen_trial_unique"
            ),
            models.CheckConstraint(
                condition=~Q(screen=Screen.CALIBRATION), name="screen_trial_not_calibration"
            ),
            models.CheckConstraint(
                condition=(
                    Q(answer__isnull=True, correct__isnull=True, answered_at__isnull=True)
                    | Q(
                        answer__gte=1,
                        answer__lte=3,
                        correct__isnull=False,
                        answered_at__isnull=False,
                    )
                ),
                name="screen_trial_answered_whole",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.participant} {self.screen} {self.position}"


class Event(models.Model):
    class Kind(models.TextChoices):
        PLAY = "play", "Play"
        PAUSE = "pause", "Pause"
        ENDED = "ended", "Ended"
        HIDDEN = "hidden", "Tab hidden"
        VISIBLE = "visible", "Tab visible again"
        SELECT = "select", "Object selected"
        UNSELECT = "unselect", "Object unselected"
        NONE = "none", "None of these chosen"
        NONE_OFF = "none-off", "None of these unchosen"
        RATE = "rate", "Rating point chosen"
        ERROR = "error", "Audio error"
        TECHNICAL = "technical", "Left after a technical problem"

    participant = models.ForeignKey(Participant, on_delete=models.CASCADE, related_name="events")
    step = models.CharField(max_length=20)
    kind = models.CharField(max_length=10, choices=Kind.choices)
    question = models.CharField(max_length=2, blank=True)
    object_slug = models.CharField(max_length=50, blank=True)
    utterance = models.PositiveIntegerField(null=True, blank=True)
    value = models.FloatField(
        null=True,
        blank=True,
        help_text="Seconds played (pause/ended) or hidden (visible); the point chosen (rate).",
    )
    client_ms = models.FloatField(help_text="Client clock, milliseconds since the page loaded.")
    server_at = models.DateTimeField()

    class Meta:
        ordering = ["participant", "server_at", "pk"]

    def __str__(self) -> str:
        return f"{self.participant} {self.kind}"


class DeclineCount(models.Model):
    study = models.OneToOneField(Study, on_delete=models.CASCADE, related_name="survey_declines")
    count = models.PositiveIntegerField(default=0)

    def __str__(self) -> str:
        return f"{self.count} declined {self.study}"


class Continuation(models.Model):
    """What the speaker says next after a cell's prefix, with a placeholder for the form."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="continuations")
    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="continuations")
    prefix = models.PositiveIntegerField(help_text="The continuation follows utterances 1..prefix.")
    target = models.ForeignKey(
        SceneObject,
        on_delete=models.CASCADE,
        related_name="continuations",
        help_text="The object the continuation refers to.",
    )
    noun = models.CharField(
        max_length=50, help_text="The object's name in a noun phrase: “tube” in “that tube”."
    )
    template = models.CharField(
        max_length=200, help_text="The sentence with {form} where the form goes."
    )

    class Meta:
        ordering = ["study", "monologue__order", "prefix"]
        constraints = [
            models.UniqueConstraint(
                fields=["monologue", "prefix"], name="continuation_once_per_cell"
            ),
            models.CheckConstraint(condition=Q(prefix__gte=1), name="continuation_prefix_from_1"),
            models.CheckConstraint(
                condition=Q(template__contains=FORM_PLACEHOLDER),
                name="continuation_has_placeholder",
            ),
            models.CheckConstraint(condition=~Q(noun=""), name="continuation_noun_not_empty"),
        ]

    def __str__(self) -> str:
        return f"{self.monologue.slug} prefix {self.prefix}: {self.template}"


class SourceForm(models.Model):
    """The form one source chooses for an object right after a cell's prefix."""

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="source_forms")
    monologue = models.ForeignKey(Monologue, on_delete=models.CASCADE, related_name="source_forms")
    prefix = models.PositiveIntegerField()
    target = models.ForeignKey(SceneObject, on_delete=models.CASCADE, related_name="source_forms")
    source = models.CharField(max_length=20, choices=RatingSource.choices)
    form = models.CharField(max_length=10, choices=[(f, f) for f in FORMS])
    taken_from = models.CharField(
        max_length=100, help_text="Where the form was taken from: “model run 12”."
    )

    class Meta:
        ordering = ["study", "monologue__order", "prefix", "target__order", "source"]
        constraints = [
            models.UniqueConstraint(
                fields=["monologue", "prefix", "target", "source"], name="source_form_unique"
            ),
            models.CheckConstraint(condition=Q(prefix__gte=1), name="source_form_prefix_from_1"),
            models.CheckConstraint(
                condition=Q(source__in=RatingSource.values), name="source_form_known_source"
            ),
            models.CheckConstraint(condition=Q(form__in=FORMS), name="source_form_known_form"),
        ]

    def __str__(self) -> str:
        return f"{self.monologue.slug} prefix {self.prefix} {self.target.slug} {self.source}"


class Rating(models.Model):
    """A participant's rating of how natural the continuation they read sounds."""

    participant = models.OneToOneField(Participant, on_delete=models.CASCADE, related_name="rating")
    source = models.CharField(max_length=20, choices=RatingSource.choices)
    form = models.CharField(max_length=10, choices=[(f, f) for f in FORMS])
    target_slug = models.CharField(max_length=50)
    sentence = models.CharField(max_length=300, help_text="The continuation as it was shown.")
    value = models.PositiveSmallIntegerField(help_text="1 (very unnatural) to 7 (very natural).")
    answered_at = models.DateTimeField()
    seconds_taken = models.FloatField(null=True, blank=True)

    class Meta:
        ordering = ["participant"]
        constraints = [
            models.CheckConstraint(
                condition=Q(value__gte=RATING_MIN, value__lte=RATING_MAX),
                name="rating_value_1_to_7",
            ),
        ]

    def __str__(self) -> str:
        return f"{self.participant} rated {self.value}"


class DataAudit(models.Model):
    """One action on a study's participant data: who did it and when, never whose data it was."""

    class Action(models.TextChoices):
        EXPORT = "export", "Downloaded an export"
        PARTICIPANT_EXPORT = "participant-export", "Downloaded one participant's data"
        ERASURE = "erasure", "Erased a participant's data"
        WITHDRAWAL = "withdrawal", "A participant withdrew"
        PSEUDONYMISATION = "pseudonymisation", "Pseudonymised platform ids"

    study = models.ForeignKey(Study, on_delete=models.CASCADE, related_name="data_audit")
    action = models.CharField(max_length=20, choices=Action.choices)
    user = models.ForeignKey(
        settings.AUTH_USER_MODEL, on_delete=models.SET_NULL, null=True, blank=True, related_name="+"
    )
    # Kept beside the user: the record still says who after the account is deleted.
    actor = models.CharField(
        max_length=150, help_text="The researcher's user name, or who else acted."
    )
    detail = models.CharField(max_length=300, blank=True)
    at = models.DateTimeField(default=timezone.now)

    class Meta:
        ordering = ["-at", "-pk"]
        indexes = [models.Index(fields=["study", "-at"], name="data_audit_recent")]

    def __str__(self) -> str:
        return f"{self.study.slug}: {self.get_action_display()} by {self.actor}"


# The Prolific link's models live beside its client and services; importing them here is what
# registers them with the survey app.
from survey.prolific.models import (  # noqa: E402, F401
    ProlificAction,
    ProlificLink,
    ProlificSubmission,
    ProlificTask,
)
