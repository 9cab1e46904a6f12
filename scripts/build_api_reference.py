"""Build the rendered API reference (HTML, from the docstrings) with pdoc.

    python scripts/build_api_reference.py [--out docs/api]

Documents the core package ``metaswarm`` and every plugin package installed through the
entry-point group ``metaswarm.plugins`` (the built-in ones and any third party's), so a new
plugin appears without editing this script. Exits non-zero if pdoc reports a problem.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import sys
import warnings
from pathlib import Path


def plugin_packages() -> list[str]:
    """Top-level packages of the installed metaswarm plugins, sorted, without duplicates."""
    names = {ep.value.split(":")[0].split(".")[0] for ep in importlib.metadata.entry_points(group="metaswarm.plugins")}
    names.discard("metaswarm")  # the core's own commands (plugin "core") live in the core package
    return sorted(names)


def build(out: Path) -> list[str]:
    """Render ``metaswarm`` and the plugin packages into ``out``; returns the module names documented."""
    import pdoc
    import pdoc.render

    modules = ["metaswarm", *plugin_packages()]
    pdoc.render.configure(docformat="restructuredtext", footer_text="metaswarm API reference")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a docstring pdoc cannot render is a defect, not noise
        pdoc.pdoc(*modules, output_directory=out)
    return modules


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/api"), help="output directory (default docs/api)")
    args = parser.parse_args(argv)
    modules = build(args.out)
    print(f"API reference of {', '.join(modules)} written to {args.out / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
