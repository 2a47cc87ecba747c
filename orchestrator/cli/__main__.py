"""`python -m orchestrator.cli`: the twolink command."""
import sys

from orchestrator.cli.main import main

sys.exit(main())
