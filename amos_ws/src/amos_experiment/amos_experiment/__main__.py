"""``python -m amos_experiment``: the experiment's command line (amos_experiment.run_experiment)."""

import sys

from amos_experiment.run_experiment import main

sys.exit(main())
