"""MkDocs hook: write the generated pages (verification.docs_pages) before every build."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def on_pre_build(config, **kwargs):
    from verification.docs_pages import write_generated

    write_generated(Path(config["docs_dir"]), ROOT)
