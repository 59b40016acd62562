"""sphinx-gallery's matplotlib scraper, saving as the package saves its own figures.

``suspension.figures.plots.save`` and the CLI's ``--plot`` write figures with
``bbox_inches="tight"``, and some figures (``plots.mode_shapes``) leave their long
tick labels to that bounding box. The class lives in a module, not in ``conf.py``,
because the configuration is pickled with the environment.
"""

from __future__ import annotations


class TightMatplotlibScraper:
    def __repr__(self) -> str:  # stable: sphinx-gallery compares configurations by repr
        return "TightMatplotlibScraper()"

    def __call__(self, block, block_vars, gallery_conf, **kwargs):
        from sphinx_gallery.scrapers import matplotlib_scraper

        return matplotlib_scraper(block, block_vars, gallery_conf, bbox_inches="tight",
                                  **kwargs)
