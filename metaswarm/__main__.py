"""``python -m metaswarm``: the same command line as the ``metaswarm`` script."""

from metaswarm.cli.main import console_main

if __name__ == "__main__":
    console_main()
