"""``swarmctl replay``: a recorded flight read back, debriefed, drawn or re-broadcast."""
