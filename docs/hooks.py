"""MkDocs hook: write the generated pages (verification.docs_pages) before every build.

``verification`` is the project's own code, not installed: it is imported from the project's
folder, put first on Python's path when the build starts (not when MkDocs loads this file:
its plugins may rearrange the path in between)."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def on_pre_build(config, **kwargs):
    if str(ROOT) not in sys.path[:1]:
        sys.path.insert(0, str(ROOT))
    from verification.docs_pages import write_generated

    write_generated(Path(config["docs_dir"]), ROOT)
