import sys

from pmfsm.cli import main

sys.exit(main())
