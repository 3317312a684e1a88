import sys

from pmfsm.cli import main

if __name__ == "__main__":  # guard: spawned collector workers re-import the main module
    sys.exit(main())
