"""``python -m validation.cli``."""

from validation.cli.main import main

if __name__ == "__main__":
    raise SystemExit(main())
