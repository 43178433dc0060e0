"""`python -m hexapod ...`: the `hexapod` command (see `hexapod.cli`)."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
