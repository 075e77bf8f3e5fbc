"""Ready-made platforms: the paper's example (both readings) and a general 6-6 Gough–Stewart hexapod."""
from .paper import PUBLISHED, paper_platform, paper_points

__all__ = ["paper_platform", "paper_points", "PUBLISHED"]
