"""A run's evaluation as a report, a module per section; callers import from the section's module.

``page`` (the report's context and the self-contained HTML file), ``tables``, ``referring_forms``
(the form models), ``figure_files``, ``downloads`` (CSV tables and model.json), ``comparison``
(two runs side by side) and ``shown`` (the evaluation a report shows).
"""
