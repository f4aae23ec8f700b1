"""``python -m acrobot.cli``: the same as the ``acrobot`` command."""

from . import main

if __name__ == "__main__":  # not on import (the documentation imports every module)
    raise SystemExit(main())
