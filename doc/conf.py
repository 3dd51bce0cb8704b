# Sphinx configuration of the DEMFEM documentation (doc/src/*.rst, LAMMPS .rst format).
#
#   sphinx-build -W -b html -c doc doc/src <outdir>
#
# ctest runs exactly this as the test `docs.html` (label docs), so a page that does not build
# cleanly fails `make test`.  Plain Sphinx lacks two things the LAMMPS manual provides, and
# both are supplied here explicitly, nothing more:
#   - the LAMMPS pages that :doc: links point to (fix, minimize, ...), which are not in this
#     tree: LAMMPS_PAGES lists them and they resolve to the LAMMPS online manual; any other
#     unknown :doc: target is still a warning, hence an error;
#   - a Pygments lexer for `.. code-block:: LAMMPS`.
import os

from docutils import nodes
from pygments.lexer import RegexLexer, bygroups
from pygments.token import Comment, Keyword, Name, Number, String, Text

project = "DEMFEM"
copyright = "the DEMFEM developers"
root_doc = "Manual_demfem"
exclude_patterns = []
extensions = ["sphinx.ext.mathjax"]
html_theme = "alabaster"
html_static_path = []
html_show_sourcelink = False

# MathJax: the Debian package libjs-mathjax when it is installed (pages then render offline),
# otherwise Sphinx's default (a CDN).
_LOCAL_MATHJAX = "/usr/share/javascript/mathjax/MathJax.js"
if os.path.exists(_LOCAL_MATHJAX):
    mathjax_path = "file://" + _LOCAL_MATHJAX + "?config=TeX-AMS-MML_HTMLorMML"

# LAMMPS manual pages that DEMFEM pages link to with :doc:.  Add a page here when a DEMFEM
# page starts linking to it.
LAMMPS_MANUAL = "https://docs.lammps.org/"
LAMMPS_PAGES = {
    "atom_style",
    "balance",
    "comm_modify",
    "compute",
    "compute_displace_atom",
    "compute_pair",
    "compute_pair_local",
    "compute_pe_atom",
    "compute_reduce",
    "compute_stress_atom",
    "dump",
    "fix",
    "fix_ave_time",
    "fix_balance",
    "fix_box_relax",
    "fix_freeze",
    "fix_gravity",
    "fix_modify",
    "fix_nve_sphere",
    "fix_pour",
    "fix_property_atom",
    "fix_store_state",
    "fix_wall_gran",
    "fix_wall_reflect",
    "minimize",
    "neighbor",
    "pair_coeff",
    "pair_gran",
    "pair_granular",
    "pair_modify",
    "plugin",
    "read_restart",
    "restart",
    "run_style",
    "thermo_style",
    "thermo_modify",
    "units",
    "variable",
    "write_restart",
}


def _lammps_doc_link(app, env, node, contnode):
    """Resolve a :doc: link to a LAMMPS manual page listed in LAMMPS_PAGES."""
    if node.get("reftype") != "doc" or node.get("reftarget") not in LAMMPS_PAGES:
        return None
    ref = nodes.reference("", "", internal=False,
                          refuri=LAMMPS_MANUAL + node["reftarget"] + ".html")
    ref.append(contnode)
    return ref


class LammpsLexer(RegexLexer):
    """Input scripts of LAMMPS: a command word, arguments, # comments, $ variables."""

    name = "LAMMPS"
    aliases = ["LAMMPS", "lammps"]
    tokens = {
        "root": [
            (r"\s+", Text),
            (r"#.*$", Comment.Single),
            (r"^(\s*)([a-z_][a-z0-9_/]*)", bygroups(Text, Keyword)),
            (r"\$\{[^}]*\}|\$[A-Za-z]|v_\w+|c_\w+|f_\w+", Name.Variable),
            (r'"[^"]*"|\'[^\']*\'', String),
            (r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\b", Number),
            (r"&$", Text),
            (r"\S+", Text),
        ],
    }


def setup(app):
    app.add_lexer("LAMMPS", LammpsLexer)
    app.connect("missing-reference", _lammps_doc_link)
