"""The study builder: the researcher's pages and forms for a study's material (templates/studies/)."""
