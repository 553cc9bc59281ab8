"""Variation operators as plain array kernels (population in, population out)."""

from .de import de_rand_1_bin, pick_distinct
from .pm import mutate_pm
from .repair import repair_bounce_back, repair_clip
from .sbx import cross_sbx

__all__ = ["cross_sbx", "mutate_pm", "de_rand_1_bin", "pick_distinct",
           "repair_clip", "repair_bounce_back"]
