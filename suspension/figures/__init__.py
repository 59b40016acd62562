"""Figures: the plots of every result, and the second process that draws the study's."""
