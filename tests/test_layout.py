"""The package layout: roles in layers, no import cycle, no private name
imported across modules, modules of a readable size.

The import graph is read from the source (``ast``), function-level imports
included, so a cycle hidden behind a late import is found too.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("models", "design")

# each layer imports only from the layers before it (and from itself), in the order the data
# flows: a model, its criteria, a problem, the paper's, its optima, fronts, sweeps, and last
# the command line and reports of the studies (design.study); design.files (every file
# written whole) is below them all
LAYERS = ("models", "design.files", "design.evaluate", "design.problem", "design.paper",
          "design.optimize", "design.fronts", "design.sweep", "design.study")
# design.study, one concept per module, each importing only the ones before it; the
# facade cli (one namespace for the studies) comes after the concepts it gathers
STUDY_LAYERS = ("errors", "arguments", "flags", "checks", "groups", "folders", "progress",
                "entry", "cli", "design_flags", "timing", "report", "figures", "html")
MAX_CODE_LINES = 600


def modules():
    """``{dotted name: path}`` of every module of the packages."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def imports(name, path):
    """``[(module imported, names, line)]`` of one module, relative imports resolved."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, (), node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([base] if base else []))
            out.append((base, tuple(a.name for a in node.names), node.lineno))
    return out


def internal(target, known):
    """The module of ours that ``target`` names (its longest known prefix), or None."""
    parts = target.split(".")
    for i in range(len(parts), 0, -1):
        if ".".join(parts[:i]) in known:
            return ".".join(parts[:i])
    return None


def layer(name):
    matches = [i for i, l in enumerate(LAYERS) if name == l or name.startswith(l + ".")]
    return max(matches) if matches else None


def graph():
    mods = modules()
    edges = {}
    for name, path in mods.items():
        edges[name] = set()
        for target, names, _ in imports(name, path):
            t = internal(target, mods)
            if t is None:
                continue
            edges[name].add(t)
            for n in names:  # "from design.evaluate import shooting" names a module
                if f"{t}.{n}" in mods:
                    edges[name].add(f"{t}.{n}")
    return edges


def test_no_import_cycle():
    edges = graph()
    # Tarjan's strongly connected components; a component of two or more is a cycle
    index, low, stack, on, cycles, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w == v or w not in edges:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    assert cycles == []


def test_layers_import_only_downwards():
    bad = []
    for name, targets in graph().items():
        for t in targets:
            if layer(name) is not None and layer(t) is not None and layer(t) > layer(name):
                bad.append(f"{name} -> {t}")
    assert bad == []


def test_the_study_layer_flows_in_one_direction():
    """Every module of design.study has its place in STUDY_LAYERS and imports only
    the ones before it; the library never goes through the studies' facade."""
    mods = modules()
    study = sorted(n.rpartition(".")[2] for n in mods if n.startswith("design.study."))
    assert study == sorted(STUDY_LAYERS)
    bad = []
    for name, targets in graph().items():
        for t in targets:
            if name.startswith("design.study.") and t.startswith("design.study."):
                a, b = (STUDY_LAYERS.index(x.rpartition(".")[2]) for x in (name, t))
                if b > a:
                    bad.append(f"{name} -> {t}")
            if t == "design.study.cli" and name != "design.study.cli":
                bad.append(f"{name} -> {t} (import the concept's module)")
    assert bad == []


def study_scripts():
    """``{name: path}`` of the scripts of studies/ (``_name``: their private modules)."""
    return {p.stem: p for p in sorted((ROOT / "studies").glob("*.py")) if p.stem != "__init__"}


def test_studies_sit_on_top():
    """The library imports no study; a study imports the library and the studies'
    private modules (``studies/_name.py``), never another study."""
    bad = [f"{name} -> {t}" for name, path in modules().items()
           for t, _, _ in imports(name, path) if t == "studies" or t.startswith("studies.")]
    scripts = study_scripts()
    for stem, path in scripts.items():
        for t, names, line in imports(f"studies.{stem}", path):
            targets = [t] + [f"{t}.{n}" for n in names]
            for target in targets:
                other = target.partition("studies.")[2] if target.startswith("studies.") else ""
                if other in scripts and not other.startswith("_"):
                    bad.append(f"studies/{stem}.py:{line} imports the study {other}")
    assert bad == []


def test_one_path_to_ipopt():
    """Every IPOPT solver is built in design.optimize.nlp (its options, its one
    formulation of a problem); a front or a study asks it for one."""
    bad = []
    for name, path in [*modules().items(), *((f"studies.{k}", p) for k, p in study_scripts().items())]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and node.attr in ("nlpsol", "qpsol") \
                    and isinstance(node.ctx, ast.Load) and name != "design.optimize.nlp":
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert bad == []


def test_sorting_has_no_solver():
    """design.fronts.dominance sorts and measures points: it imports no solver."""
    path = modules()["design.fronts.dominance"]
    assert not {t for t, _, _ in imports("design.fronts.dominance", path)} & {"casadi",
                                                                             "design.optimize"}


def test_no_private_name_crosses_a_module():
    mods = modules()
    bad = []
    for name, path in mods.items():
        for target, names, line in imports(name, path):
            if internal(target, mods) is None:
                continue
            bad += [f"{path.relative_to(ROOT)}:{line} imports {n} from {target}"
                    for n in names if n.startswith("_") and n != "__future__"]
    assert bad == []


def code_lines(path):
    """Lines that are neither blank, comments nor docstrings."""
    source = path.read_text()
    doc = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) \
                and isinstance(node.value.value, str):
            doc.update(range(node.lineno, node.end_lineno + 1))
    return sum(1 for i, line in enumerate(source.splitlines(), 1)
               if line.strip() and not line.strip().startswith("#") and i not in doc)


@pytest.mark.parametrize("name", sorted(modules()))
def test_module_size(name):
    assert code_lines(modules()[name]) <= MAX_CODE_LINES
