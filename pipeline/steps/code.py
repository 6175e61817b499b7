"""The code a rule runs, found from the modules' real imports, and the digest that stands for
it as the rule's declared input (workflow/rules/common.smk, rule code_digest).

A rule names the modules it calls; its code is those modules, every project module they import
(at any depth of the code, so a lazy import inside a function counts too), the parent
packages Python runs first (with what their import runs) and the data files of every package
among them (the files beside its modules that are not Python: the OpenFOAM templates, the
calibrated flow model's fit). Nothing is listed by hand, so a new import is a new input.
"""

from __future__ import annotations

import ast
import hashlib
from collections.abc import Iterable
from pathlib import Path

#: The project's own top-level packages; an import of anything else (numpy, gmsh, the
#: standard library) is a dependency the environment pins, not code of the project.
PROJECT_PACKAGES = ("channel_format", "pipeline", "reduced_model", "verification")


def module_path(module: str, root: Path) -> Path | None:
    """The file of ``module`` (``a.b`` -> ``a/b.py`` or ``a/b/__init__.py``) under ``root``,
    or None when it is not a module of the project."""
    if module.split(".")[0] not in PROJECT_PACKAGES:
        return None
    base = root.joinpath(*module.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _package_of(module: str, path: Path) -> str:
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


def _is_type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"))


def _import_nodes(tree: ast.AST, load_time_only: bool):
    """The import statements of a module's code; with ``load_time_only``, those its import
    runs (not inside a function, nor under ``if TYPE_CHECKING``)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        if load_time_only and (isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                 ast.Lambda)) or _is_type_checking(node)):
            continue
        todo.extend(ast.iter_child_nodes(node))


def imported_modules(module: str, path: Path, root: Path,
                     load_time_only: bool = False) -> set[str]:
    """The project modules ``module`` (its file ``path``) imports: an ``import a.b`` gives
    ``a.b`` (and ``a``, the name it binds), a ``from a import b`` gives ``a.b`` where that is a
    module, else ``a`` (the parents are the caller's to add); a relative import is resolved
    against the module's package. Anywhere in its code (a lazy import inside a function
    counts), or with ``load_time_only`` only what importing it runs."""
    found = set()
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in _import_nodes(tree, load_time_only):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.update((alias.name, alias.name.split(".")[0]))
            continue
        if node.level:
            package = _package_of(module, path).split(".")
            package = package[:len(package) - (node.level - 1)]
            base = ".".join(package + ([node.module] if node.module else []))
        else:
            base = node.module
        submodules = {f"{base}.{alias.name}" for alias in node.names
                      if module_path(f"{base}.{alias.name}", root) is not None}
        found.update(submodules)
        if len(submodules) < len(node.names):  # a name of the package itself
            found.add(base)
    return {name for name in found if module_path(name, root) is not None}


def _parents(module: str) -> list[str]:
    parts = module.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def package_data(package_dir: Path) -> list[Path]:
    """The files of a package that are not Python: everything under its folder but its
    modules, its subpackages (which own their data) and caches."""
    out = []
    for path in sorted(package_dir.rglob("*")):
        if not path.is_file() or path.suffix in (".py", ".pyc") or "__pycache__" in path.parts:
            continue
        owner = path.parent
        while owner != package_dir and not (owner / "__init__.py").is_file():
            owner = owner.parent
        if owner == package_dir:
            out.append(path)
    return out


def code_files(modules: Iterable[str], root: Path = Path("."),
               exclude: Iterable[str] = ()) -> list[str]:
    """Every file of the code that running ``modules`` runs (the module docstring), as sorted
    paths relative to ``root``, the project's folder; ``exclude``: files (relative paths)
    left out, a rule's own output (the calibration writes the fit the calibrated model
    reads).

    A module that is imported (or named) counts with all its code; a package that is only the
    parent of one counts with what its import runs (a lazy export in its ``__getattr__`` runs
    only for a module that imports the package itself, and then counts)."""
    root = Path(root)
    paths: dict[str, Path] = {}
    scanned: dict[str, bool] = {}  # module -> scanned in full (else at load time only)
    todo = [(module, True) for module in modules]
    while todo:
        module, in_full = todo.pop()
        if scanned.get(module) is True or (module in scanned and not in_full):
            continue
        path = module_path(module, root)
        if path is None:
            raise ValueError(f"{module}: not a module of the project under {root.resolve()}")
        paths[module], scanned[module] = path, in_full
        todo.extend((parent, False) for parent in _parents(module))
        todo.extend((name, True) for name in
                    imported_modules(module, path, root, load_time_only=not in_full))
    files = set(paths.values())
    for path in list(files):
        if path.name == "__init__.py":
            files.update(package_data(path.parent))
    skipped = {Path(f).as_posix() for f in exclude}
    return sorted(p for p in (f.relative_to(root).as_posix() for f in files) if p not in skipped)


def code_digest_step(files: list[Path], out: Path) -> None:
    """One line ``SHA256  PATH`` per file, sorted by path: the digest that stands for a rule's
    code (workflow/rules/common.smk, rule code_digest); the same files give the same bytes."""
    lines = [f"{hashlib.sha256(Path(f).read_bytes()).hexdigest()}  {Path(f).as_posix()}"
             for f in sorted(files, key=lambda f: Path(f).as_posix())]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")
