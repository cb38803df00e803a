"""The package imports its own modules at the top of each module, never inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

import rewardlfd

PACKAGE = Path(rewardlfd.__file__).parent


def _own(node: ast.Import | ast.ImportFrom) -> bool:
    if isinstance(node, ast.ImportFrom):
        return node.level > 0 or (node.module or "").split(".")[0] == "rewardlfd"
    return any(alias.name.split(".")[0] == "rewardlfd" for alias in node.names)


def function_local_imports(source: str) -> list[int]:
    """Line numbers of imports of the package's own modules inside a function of ``source``."""
    found: list[int] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef)
            if in_function and isinstance(child, ast.Import | ast.ImportFrom) and _own(child):
                found.append(child.lineno)
            visit(child, inside)

    visit(ast.parse(source), False)
    return found


def test_the_finder_sees_a_function_local_import() -> None:
    source = "import os\n\ndef f():\n    from rewardlfd import model\n    import json\n"
    assert function_local_imports(source) == [4]
    assert function_local_imports("from rewardlfd import model\n") == []


def test_no_module_imports_its_own_package_inside_a_function() -> None:
    offenders = [
        f"{path.relative_to(PACKAGE.parent)}:{line}"
        for path in sorted(PACKAGE.rglob("*.py"))
        for line in function_local_imports(path.read_text(encoding="utf-8"))
    ]
    assert offenders == [], "imports of rewardlfd inside functions: " + ", ".join(offenders)
