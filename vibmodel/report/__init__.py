"""Self-contained HTML report of a platform: model, modes, resonances, Bode plots, responses, beating."""
from .html import build_report
from .render import render_html, write_report

__all__ = ["build_report", "render_html", "write_report"]
