"""mkdocs hook: add the notebooks of `notebooks/` (outside `docs/`) to the site's files, as
`notebooks/NAME.ipynb`, before mkdocs-jupyter turns them into pages. They are rendered as stored
(`execute: false`); the test suite is what executes them."""

import pathlib

from mkdocs.plugins import event_priority
from mkdocs.structure.files import File

ROOT = pathlib.Path(__file__).resolve().parents[2]


@event_priority(100)  # before mkdocs-jupyter's on_files
def on_files(files, config):
    for path in sorted((ROOT / "notebooks").glob("*.ipynb")):
        files.append(
            File(
                f"notebooks/{path.name}",
                src_dir=str(ROOT),
                dest_dir=config["site_dir"],
                use_directory_urls=config["use_directory_urls"],
            )
        )
    return files
