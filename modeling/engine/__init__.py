"""Pure numerical core of Givenness: the Cognitive Status Filter, the FSM and their evaluation."""
