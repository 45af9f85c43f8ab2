"""The web room of ``sgim teach``: a page where a person demonstrates, and the learner's live view.

Above the learner and the teachers: nothing below imports it. ``server`` serves the page and its JSON API,
``live`` makes the live view's snapshots, ``teach`` runs a learner with people among its teachers.
"""
