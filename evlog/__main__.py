"""``python -m evlog``: the same command line as the ``evlog`` script."""

from evlog.cli import main

main()
