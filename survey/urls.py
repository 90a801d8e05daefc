"""URL routes of the survey app: participant pages under /s/, researcher pages under /survey/."""

from django.urls import path

from survey import data_rights_views, screen_views, views
from survey.prolific import views as prolific_views

app_name = "survey"

participant = "s/<slug:slug>/p/<str:token>/"

urlpatterns = [
    path("s/<slug:slug>/", views.entry, name="entry"),
    path("s/<slug:slug>/consent/", views.consent, name="consent"),
    path(f"{participant}audio-check/", views.audio_check, name="audio-check"),
    path(
        f"{participant}audio-check/word/<str:name>",
        views.audio_check_word,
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
    path(f"{participant}memorise/", views.memorise, name="memorise"),
    path(f"{participant}scene/", views.scene_picture, name="scene-picture"),
    path(f"{participant}listen/", views.listen, name="listen"),
    path(
        f"{participant}listen/audio/<int:utterance>/<str:name>",
        views.listen_audio,
        name="listen-audio",
    ),
    path(f"{participant}listen/problem/", views.technical_problem, name="technical-problem"),
    path(f"{participant}question/<str:which>/", views.question, name="question"),
    path(f"{participant}rate/", views.rate, name="rate"),
    path(f"{participant}attention/", views.attention, name="attention"),
    path(
        f"{participant}attention/picture/<int:index>/",
        views.attention_picture,
        name="attention-picture",
    ),
    path(f"{participant}about-you/", views.demographics, name="demographics"),
    path(f"{participant}finish/", views.finish, name="finish"),
    path(f"{participant}ended/", views.problem_end, name="problem-end"),
    path(f"{participant}events/", views.events, name="events"),
    path("s/<slug:slug>/withdraw/<str:signed>/", data_rights_views.withdraw, name="withdraw"),
    path("survey/<slug:slug>/", views.dashboard, name="dashboard"),
    path("survey/<slug:slug>/settings/", views.settings_page, name="settings"),
    path("survey/<slug:slug>/rating/", views.rating_setup, name="rating"),
    path(
        "survey/<slug:slug>/rating/continuation/",
        views.rating_continuation,
        name="rating-continuation",
    ),
    path(
        "survey/<slug:slug>/rating/every-cell/",
        views.rating_continuations_fill,
        name="rating-every-cell",
    ),
    path("survey/<slug:slug>/test-run/", views.test_run, name="test-run"),
    path("survey/<slug:slug>/export/<str:kind>/", views.export, name="export"),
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
