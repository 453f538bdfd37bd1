"""mkdocs hook: every public name of jaxcontact has an API entry, and API entries use public names.

The public names are those `jaxcontact/__init__.py` exports (read statically, nothing is imported).
A warning (so an error under `mkdocs build --strict`) names each public object that no page shows
with a `::: jaxcontact.NAME` block, and each block that goes through a private path
(`jaxcontact._module.NAME`), since the private modules may move."""

import ast
import logging
import pathlib
import re

log = logging.getLogger("mkdocs.hooks.api_coverage")
INIT = pathlib.Path(__file__).resolve().parents[2] / "jaxcontact" / "__init__.py"
BLOCK = re.compile(r"^:::\s+(jaxcontact(?:\.[A-Za-z_]\w*)+)", re.MULTILINE)
_shown: dict[str, str] = {}


def public_names() -> set[str]:
    names = set()
    for node in ast.parse(INIT.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ImportFrom):
            names.update(a.asname for a in node.names if a.asname and a.asname == a.name)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return {n for n in names if not n.startswith("_")}


def on_pre_build(config):
    _shown.clear()


def on_page_markdown(markdown, page, config, files):
    for identifier in BLOCK.findall(markdown):
        parts = identifier.split(".")
        if any(p.startswith("_") for p in parts[1:]):
            log.warning(f"{page.file.src_uri}: '::: {identifier}' uses a private path; use 'jaxcontact.NAME'")
        _shown.setdefault(parts[1], page.file.src_uri)
    return markdown


def on_env(env, config, files):
    missing = sorted(public_names() - set(_shown), key=str.lower)
    if missing:
        log.warning(
            "public names of jaxcontact with no '::: jaxcontact.NAME' block on any page: "
            + ", ".join(missing)
        )
    return env
