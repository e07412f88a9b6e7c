"""``swarmctl train``: the paper's learners flown over repeated missions, carrying their
Q-tables."""
