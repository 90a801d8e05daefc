"""Recruitment on Prolific from the app: its researcher API, the study's link to it, the review."""
