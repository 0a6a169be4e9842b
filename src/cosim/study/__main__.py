"""``python -m cosim.study run|recommend|bench ...``: the same as ``python -m cosim study ...``."""
import sys

from cosim.cli import main

sys.exit(main(["study", *sys.argv[1:]]))
