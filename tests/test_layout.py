"""The package's layout is its architecture: each room imports only the rooms below it (as
each subpackage's docstring says), found from the modules' real imports (at any depth of the
code, so a lazy import counts too)."""

import ast
from pathlib import Path

import reduced_model

PACKAGE = Path(reduced_model.__file__).parent
SPINE = {"defaults", "keys", "errors", "processes"}
#: What each room may import; a room is a subpackage or a module of the package's top level.
ALLOWED = {
    "keys": set(), "errors": set(), "processes": set(), "defaults": {"keys"},
    "fem": SPINE, "flow": SPINE,
    "bodies": SPINE | {"fem"},
    "dynamics": SPINE | {"fem", "flow", "bodies"},
    "io": SPINE | {"fem", "flow", "bodies", "dynamics"},
    # the measures of one run (studies.metrics imports nothing of the package) judge a run
    "runner": SPINE | {"fem", "flow", "bodies", "dynamics", "io", "studies.metrics"},
    "studies": SPINE | {"fem", "flow", "bodies", "dynamics", "io", "runner"},
    "cli": SPINE | {"fem", "flow", "bodies", "dynamics", "io", "runner", "studies"},
}


def _room(module: str) -> str:
    parts = module.split(".")[1:]
    return parts[0] if parts else ""


def _is_module(name: str) -> bool:
    return (PACKAGE / f"{name}.py").is_file() or (PACKAGE / name).is_dir()


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "reduced_model":  # a module or subpackage, or the root's name
                yield from (f"reduced_model.{a.name}" if _is_module(a.name) else "reduced_model"
                            for a in node.names)
            elif node.module.startswith("reduced_model."):
                yield node.module
        elif isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name.startswith("reduced_model."))


def test_every_room_imports_only_the_rooms_below_it():
    wrong = []
    for path in sorted(PACKAGE.rglob("*.py")):
        relative = path.relative_to(PACKAGE)
        room = relative.parts[0].removesuffix(".py")
        if room in ("__init__", "__main__"):
            continue
        for target in _imports(path):
            to = _room(target)
            dotted = ".".join(target.split(".")[1:3])
            if to in (room, "") or to in ALLOWED[room] or dotted in ALLOWED[room]:
                continue
            wrong.append(f"{relative} imports {target}")
    assert not wrong, "\n".join(wrong)


def test_every_subpackage_says_what_it_holds_and_may_import():
    for init in PACKAGE.glob("*/__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert len(doc) > 100 and "import" in doc, init
    assert set(ALLOWED) >= {p.parent.name for p in PACKAGE.glob("*/__init__.py")}
