import sys

from shems_msgs_py.commands import guarded

from .cli import main

sys.exit(guarded("shems-report", main))
