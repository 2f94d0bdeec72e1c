"""``python -m flutterquell.report RUN_DIR``: write the report of a run folder."""
import sys

from .write import main_report

sys.exit(main_report(sys.argv[1] if len(sys.argv) > 1 else "."))
