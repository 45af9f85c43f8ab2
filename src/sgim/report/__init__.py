"""The report of a sweep: the paper's claims tested on the records, its figures, ``report.md`` and ``report.html``.

Above the experiment layer (it reads the records a sweep wrote) and ``sgim.plot`` (whose figures it embeds).
"""

from .build import Report, build_report

__all__ = ["Report", "build_report"]
