"""The package's layers: every module imports only its own layer or lower ones, and no module
imports another module's private (underscore) names. Checked on the source, statically."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "rfpt_jax"

#: lowest first; a module may import from its own layer and every layer before it
LAYERS = [
    {"constraints", "version", "lazy", "shipped"},
    {"analysis"},
    {"bifurcation"},  # continuation on any map F(x, p): knows no plant, config or file
    {"controllers"},
    {"plants"},
    {"engine"},
    {"io"},
    {"config"},
    {"sweep"},
    {"plot"},
    {"cli", "explore"},
]
RANK = {name: i for i, layer in enumerate(LAYERS) for name in layer}


def _layer(module: str) -> str:
    return module.split(".")[1] if "." in module else ""


def _imports(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("rfpt_jax"):
            if node.module == "rfpt_jax":
                for alias in node.names:
                    yield f"rfpt_jax.{alias.name}", [], node.lineno
            else:
                yield node.module, [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("rfpt_jax."):
                    yield alias.name, [], node.lineno


MODULES = sorted(p for p in PACKAGE.rglob("*.py") if p.parent != PACKAGE or p.name != "__init__.py")


def test_every_subpackage_has_a_layer():
    found = {p.relative_to(PACKAGE).parts[0].removesuffix(".py") for p in MODULES}
    assert found <= set(RANK), f"modules without a layer: {sorted(found - set(RANK))}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_run_down_the_layers(path):
    here = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
    for module, names, line in _imports(path):
        target = _layer(module)
        assert RANK[target] <= RANK[here], f"{path.name}:{line} ({here}) imports {module} ({target}), a higher layer"
        private = [n for n in names if n.startswith("_")]
        assert not private, f"{path.name}:{line} imports private names {private} from {module}"
