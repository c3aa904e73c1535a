"""Sphinx configuration of the schelling documentation.

Build (warnings are errors; notebooks are executed, with a cache):

    python -m sphinx -W -b html docs docs/_build/html
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE / "_ext"))

import schelling  # noqa: E402

project = "schelling"
author = "the schelling authors"
copyright = "2026, the schelling authors"
release = schelling.__version__
version = release

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinxarg.ext",
    "sphinx_copybutton",
    "schelling_docs",
    "generated",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = ["_build", "jupyter_execute", ".jupyter_cache", "**.ipynb_checkpoints",
                    "_ext"]

# ---- MyST and notebooks ----------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist", "smartquotes"]
myst_heading_anchors = 3
nb_execution_mode = "cache"  # execute at build time; reuse results while a notebook is unchanged
nb_execution_raise_on_error = True  # an error in a notebook fails the build
nb_execution_show_tb = True
nb_execution_timeout = 600
nb_merge_streams = True
nb_output_stderr = "warn"  # anything a notebook prints on stderr is a warning (an error with -W)
# tqdm warns on import inside a Jupyter kernel without ipywidgets; the bars are off there anyway.
os.environ.setdefault("PYTHONWARNINGS", "ignore:IProgress not found")
# Notebooks draw with matplotlib's inline backend; keep the figures light.
nb_ipywidgets_js = {}

# ---- API ------------------------------------------------------------------------------
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False

# ---- HTML -----------------------------------------------------------------------------
html_theme = "furo"
html_title = f"schelling {release}"
html_static_path: list[str] = []
html_theme_options = {"navigation_with_keys": True}
copybutton_prompt_text = r">>> |\.\.\. |\$ "
copybutton_prompt_is_regexp = True
