"""The one exception for input that cannot be used: every problem found, one line each."""


class Problems(ValueError):
    """Input that cannot be used; ``problems`` holds one line per fault ("file:line: problem")."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))
