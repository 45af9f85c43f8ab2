"""``python -m sgim`` is the ``sgim`` command."""

from .cli import main

main()
