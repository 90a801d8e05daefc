"""Pages of the listening survey, a module per concern; callers import from the concern's module.

``participation`` (what every participant page shares), ``joining`` (entry and consent),
``steps`` (the steps and their files) and ``research`` (the researcher's pages); the headphone
screening's pages are ``survey.screen_views``, the data rights' ``survey.data_rights_views``.
"""
