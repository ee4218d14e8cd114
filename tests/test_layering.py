"""The package's one-way flow of imports, read from the source with ``ast``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parent.parent / "hetform"

#: A module may import only modules earlier in this list.
ORDER = [
    "_blas",
    "errors",
    "model",
    "_yaml",
    "spec",
    "pebble",
    "rigidity",
    "shape",
    "structure",
    "dynamics",
    "synthesis",
    "generate",
    "check",
    "equilibria",
    "simulate",
    "robustness",
    "config",
    "batch",
    "writespec",
    "draw",
    "report",
    "formats",
    "cli",
    "__main__",
]
#: Modules that may import further modules inside function bodies (lazy imports).
LAZY_OK = {"generate"}
#: The only modules that may import the terminal libraries.
UI_LIBS = {"rich", "typer"}
UI_MODULES = {"report", "cli"}


def _imports(tree: ast.Module, module: str) -> list[tuple[str, int, bool]]:
    """``(imported module, line, inside a function)`` for every import in ``tree``.

    Relative imports are resolved against the package; ``from hetform import x`` and
    ``from . import x`` count as importing ``hetform.x`` when ``x`` is a module, else the
    package root ``hetform``.
    """
    out: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, in_func: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = in_func or isinstance(
                child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)
            )
            if isinstance(child, ast.Import):
                out.extend((a.name, child.lineno, in_func) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    base = "hetform" + (f".{base}" if base else "")
                if base == "hetform":
                    for a in child.names:
                        sub = f"hetform.{a.name}"
                        is_mod = (PKG / f"{a.name}.py").exists()
                        out.append((sub if is_mod else "hetform", child.lineno, in_func))
                else:
                    out.append((base, child.lineno, in_func))
            visit(child, inner)

    visit(tree, False)
    return out


def violations(module: str, source: str) -> list[str]:
    """Every import of ``source`` (the text of ``hetform/<module>.py``) breaking the rules."""
    tree = ast.parse(source)
    bad: list[str] = []
    rank = ORDER.index(module) if module in ORDER else None
    for name, line, in_func in _imports(tree, module):
        top = name.split(".")[0]
        if top in UI_LIBS and module not in UI_MODULES:
            bad.append(f"{module}:{line} imports {name} (only report and cli may)")
        if top == "matplotlib" and not in_func:
            bad.append(f"{module}:{line} imports {name} at module level")
        if top != "hetform" or name == "hetform":
            continue  # the package root only holds __version__ (checked below)
        target = name.split(".")[1]
        if target not in ORDER:
            bad.append(f"{module}:{line} imports {name}, which is not in the layer order")
            continue
        if rank is None:
            bad.append(f"{module}:{line} imports {name} but {module} is not in the layer order")
            continue
        if in_func and module in LAZY_OK:
            continue
        if ORDER.index(target) >= rank:
            bad.append(f"{module}:{line} imports {name}, which is not earlier in the order")
    return bad


def _modules() -> list[str]:
    return sorted(p.stem for p in PKG.glob("*.py") if p.stem != "__init__")


def test_every_module_is_in_the_order():
    assert sorted(_modules()) == sorted(ORDER)


def test_package_root_imports_nothing_of_the_package():
    # modules import `from hetform import __version__`; that is safe only while the root
    # imports none of its submodules
    tree = ast.parse((PKG / "__init__.py").read_text(encoding="utf-8"))
    assert not [n for n, _, _ in _imports(tree, "__init__") if n.startswith("hetform")]
    assert not [
        n
        for n, _, _ in _imports(tree, "__init__")
        if n.split(".")[0] in UI_LIBS | {"matplotlib", "numpy", "scipy"}
    ]


# A known violation would be listed here as {module: reason} and its test marked
# xfail(strict=True); there is none at present.
KNOWN_VIOLATIONS: dict[str, str] = {}


@pytest.mark.parametrize(
    "module",
    [
        pytest.param(m, marks=pytest.mark.xfail(strict=True, reason=KNOWN_VIOLATIONS[m]))
        if m in KNOWN_VIOLATIONS
        else m
        for m in ORDER
    ],
)
def test_module_imports_follow_the_order(module):
    source = (PKG / f"{module}.py").read_text(encoding="utf-8")
    assert violations(module, source) == []


def test_only_report_and_cli_import_rich_or_typer():
    users = set()
    for m in _modules():
        tree = ast.parse((PKG / f"{m}.py").read_text(encoding="utf-8"))
        if any(n.split(".")[0] in UI_LIBS for n, _, _ in _imports(tree, m)):
            users.add(m)
    assert users == UI_MODULES


def test_no_module_imports_matplotlib_at_module_level():
    for m in _modules():
        tree = ast.parse((PKG / f"{m}.py").read_text(encoding="utf-8"))
        assert not [
            (n, line)
            for n, line, f in _imports(tree, m)
            if n.split(".")[0] == "matplotlib" and not f
        ], m


# ----------------------------------------------------------- the checker itself can fail
@pytest.mark.parametrize(
    ("module", "source", "expect"),
    [
        ("model", "from hetform.spec import load_spec\n", "model:1 imports hetform.spec"),
        ("spec", "from . import check\n", "spec:1 imports hetform.check"),
        ("spec", "from .pebble import x\n", "spec:1 imports hetform.pebble"),
        ("check", "import hetform.check\n", "check:1 imports hetform.check"),
        ("shape", "def f():\n    from hetform.synthesis import g\n", "shape:2 imports"),
        ("check", "import rich\n", "check:1 imports rich"),
        ("synthesis", "from typer import Exit\n", "synthesis:1 imports typer"),
        ("dynamics", "import matplotlib.pyplot as plt\n", "dynamics:1 imports matplotlib.pyplot"),
        ("generate", "from hetform.cli import app\n", "generate:1 imports hetform.cli"),
        ("generate", "def f():\n    from hetform.cli import app\n", None),  # lazy: allowed
    ],
)
def test_violations_detects(module, source, expect):
    got = violations(module, source)
    if expect is None:
        assert got == []
    else:
        assert len(got) == 1 and got[0].startswith(expect), got


def test_violations_allows_earlier_modules_and_lazy_matplotlib():
    src = (
        "from __future__ import annotations\nimport numpy\nfrom hetform import __version__\n"
        "from hetform.model import Formation\nfrom .errors import HetformError\n"
        "def plot():\n    import matplotlib.pyplot as plt\n"
    )
    assert violations("check", src) == []
