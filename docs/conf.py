"""Sphinx configuration: the PyData theme, numpydoc, sphinx-gallery (its examples are executed), MyST for the
Markdown pages, and the project's own directive for the scenario reference (docs/_ext)."""

from __future__ import annotations

import os
import sys
from importlib.metadata import version as _version

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "_ext"))
os.environ.setdefault("NTRAILER_CACHE", os.path.join(os.path.dirname(__file__), "..", "out", "docs-cache"))

project = "ntrailer"
author = "the ntrailer developers"
copyright = "2026, " + author
release = version = _version("ntrailer")

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "matplotlib.sphinxext.plot_directive",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
    "sphinx_copybutton",
    "scenario_reference",
    "equations",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py", "auto_examples/*.zip",
                    "auto_examples/*.md5", "auto_examples/*.json"]
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath", "amsmath"]  # the specification is written in MyST's dollarmath

templates_path = ["_templates"]
autosummary_generate = True
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]

sphinx_gallery_conf = {
    "examples_dirs": "../examples/gallery",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": (True, "jshtml"),  # an animation a script keeps is embedded as a player
    "capture_repr": (),  # no stray reprs (Text(...), Legend ...) under the figures
    "within_subsection_order": "FileNameSortKey",
    "show_memory": False,
    "abort_on_example_error": True,
}

html_theme = "pydata_sphinx_theme"
html_title = f"ntrailer {version}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "primary_sidebar_end": [],
}
html_static_path = ["_static"]
# MathJax 3.2.2 ships with the site (docs/_static/vendor/README.md): the pages typeset offline too
mathjax_path = "vendor/mathjax/tex-svg-full.js"
mathjax3_config = {"tex": {"tags": "none"}, "svg": {"fontCache": "global"}}
html_css_files = ["ntrailer.css"]
suppress_warnings = ["config.cache"]
nitpicky = True
# offline builds have no inventories of other projects: their names are not cross-referenced
nitpick_ignore_regex = [(r"py:.*", r"(xarray|numpy|np|scipy|control|jax|heyoka|sympy|matplotlib|dask|os|pathlib|typing"
                         r"|collections|fractions|gymnasium|shapely|commonroad)(\..*)?"), (r"py:class", r"(Path|PathLike|Figure|Callable|Any|Sequence)"),
                        # type hints name the defining submodules of what ntrailer.analysis exports
                        (r"py:class", r"ntrailer\.analysis\.(equilibria|circles)\.\w+")]
smartquotes = False  # option names keep their two hyphens (--config)
