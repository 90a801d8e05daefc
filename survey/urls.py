"""URL routes of the survey app: participant pages under /s/, researcher pages under /survey/."""

from django.urls import path

from survey import views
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
    path("survey/<slug:slug>/", views.dashboard, name="dashboard"),
    path("survey/<slug:slug>/settings/", views.settings_page, name="settings"),
    path("survey/<slug:slug>/test-run/", views.test_run, name="test-run"),
    path("survey/<slug:slug>/export/<str:kind>/", views.export, name="export"),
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
