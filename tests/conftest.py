"""Shared test setup: make ``tests/reference`` (the independent FE models) importable as ``reference``."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
