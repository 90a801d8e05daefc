"""URL routes of the survey app: participant pages under /s/, researcher pages under /survey/."""

from django.urls import path

from survey import data_rights_views, screen_views
from survey.prolific import views as prolific_views
from survey.views import joining, research, steps

app_name = "survey"

participant = "s/<slug:slug>/p/<str:token>/"

urlpatterns = [
    path("s/<slug:slug>/", joining.entry, name="entry"),
    path("s/<slug:slug>/consent/", joining.consent, name="consent"),
    path(f"{participant}audio-check/", steps.audio_check, name="audio-check"),
    path(
        f"{participant}audio-check/word/<str:name>",
        steps.audio_check_word,
        name="audio-check-word",
    ),
    path(f"{participant}calibration/", screen_views.calibration, name="calibration"),
    path(
        f"{participant}calibration/sound/<str:name>",
        screen_views.calibration_sound,
        name="calibration-sound",
    ),
    path(f"{participant}headphones/", screen_views.screen, name="screen"),
    path(
        f"{participant}headphones/<int:trial>/<str:name>",
        screen_views.screen_sound,
        name="screen-sound",
    ),
    path(f"{participant}screened-out/", screen_views.screened_out, name="screened-out"),
    path(f"{participant}memorise/", steps.memorise, name="memorise"),
    path(f"{participant}scene/", steps.scene_picture, name="scene-picture"),
    path(f"{participant}listen/", steps.listen, name="listen"),
    path(
        f"{participant}listen/audio/<int:utterance>/<str:name>",
        steps.listen_audio,
        name="listen-audio",
    ),
    path(f"{participant}listen/problem/", steps.technical_problem, name="technical-problem"),
    path(f"{participant}question/<str:which>/", steps.question, name="question"),
    path(f"{participant}rate/", steps.rate, name="rate"),
    path(f"{participant}attention/", steps.attention, name="attention"),
    path(
        f"{participant}attention/picture/<int:index>/",
        steps.attention_picture,
        name="attention-picture",
    ),
    path(f"{participant}about-you/", steps.demographics, name="demographics"),
    path(f"{participant}finish/", steps.finish, name="finish"),
    path(f"{participant}ended/", steps.problem_end, name="problem-end"),
    path(f"{participant}events/", steps.events, name="events"),
    path("s/<slug:slug>/withdraw/<str:signed>/", data_rights_views.withdraw, name="withdraw"),
    path("survey/<slug:slug>/", research.dashboard, name="dashboard"),
    path("survey/<slug:slug>/settings/", research.settings_page, name="settings"),
    path("survey/<slug:slug>/rating/", research.rating_setup, name="rating"),
    path(
        "survey/<slug:slug>/rating/continuation/",
        research.rating_continuation,
        name="rating-continuation",
    ),
    path(
        "survey/<slug:slug>/rating/every-cell/",
        research.rating_continuations_fill,
        name="rating-every-cell",
    ),
    path("survey/<slug:slug>/test-run/", research.test_run, name="test-run"),
    path("survey/<slug:slug>/export/<str:kind>/", research.export, name="export"),
    path("survey/<slug:slug>/data-rights/", data_rights_views.data_rights, name="data-rights"),
    path(
        "survey/<slug:slug>/data-rights/export/",
        data_rights_views.participant_download,
        name="participant-export",
    ),
    path("survey/<slug:slug>/data-rights/erase/", data_rights_views.erase, name="erase"),
    path("survey/<slug:slug>/audit/", data_rights_views.audit_log, name="audit"),
    path("survey/<slug:slug>/prolific/", prolific_views.prolific_page, name="prolific"),
    path(
        "survey/<slug:slug>/prolific/token/", prolific_views.prolific_token, name="prolific-token"
    ),
    path(
        "survey/<slug:slug>/prolific/setup/", prolific_views.prolific_setup, name="prolific-setup"
    ),
    path(
        "survey/<slug:slug>/prolific/work/<str:kind>/",
        prolific_views.prolific_work,
        name="prolific-work",
    ),
]
