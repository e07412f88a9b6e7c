"""``swarmctl drill``: the fault drills of ``missions/drills/`` flown and judged
(docs/reliability.md): ``catalog`` (the drills and their promises), ``run`` (fly one),
``audit`` (its figures from the record), ``forger`` and ``kill`` (the harnesses of the
forged-traffic and kill-and-resume drills), ``table`` (the verdict table), ``command`` (the CLI).
"""
