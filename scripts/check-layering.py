#!/usr/bin/env python3
"""The library's layering (docs/ARCHITECTURE.md, "Layering"), checked.

Reads every `#include "volsample/..."` (and every relative `#include "..."`) in
include/volsample/** and src/** and fails when a folder includes a folder that the
table below does not allow; the front ends (cli/, python/src/) may include the
public headers and their own folder only, and a few third-party headers stay in
one folder (PRIVATE_HEADERS); docs/ARCHITECTURE.md's table must say the same as
LAYERS. It also fails when a file of the project's own tree
(include/ src/ cli/ python/ tests/ docs/) refers to a path outside the repository
(`../shared`) or to the old contract `spec/INTERFACE.md`: the contract is
docs/INTERFACE.md.

Usage: scripts/check-layering.py [--root DIR] [--quiet] [--self-test]
Exit status 0 when everything holds, 1 with one line per violation
(`file:line: rule: what`) otherwise, 2 on a usage error.
"""

# ---------------------------------------------------------------------------
# The rule table: lowest layer first. Each folder may include itself and what is
# named after its colon: a folder, or one header of a folder ("voxelize/voxel_sink.h":
# that header only); "*" means every folder listed above it. A folder may only
# name folders listed above it, so the table is a layering by construction (the
# script checks that too). Edit here; docs/ARCHITECTURE.md shows the same table.
# shapes comes before filters: the Eq. 1 integrator and tables take a Shape and
# its entity classes (filters/eq1_integrator.h, filters/eq1_tables.h). io needs
# of the pipeline only the sink interface it implements and the provenance keys
# it stores (voxelize/provenance.h, issue 18's home of the volsample_* metadata);
# sampled/ takes the same provenance keys for the molecule maps it writes.
LAYERS = """
core     :
shapes   : core
filters  : core shapes
models   : core filters shapes
voxelize : core filters shapes models
mesh     : core filters shapes models voxelize
io       : core voxelize/voxel_sink.h voxelize/provenance.h
sampled  : core filters shapes models io voxelize/provenance.h
scene    : *
render   : *
"""

# Known violations that issue 18 is removing (file, included header, who or why). Each is
# reported as a note, not a failure; one that no longer occurs is reported as
# stale so it can be deleted. Keep this list empty once the redesign is merged.
KNOWN_VIOLATIONS = """
"""

# Third-party headers that stay inside one part of the library (they compile
# slowly or are optional): `prefix : where it may be included` (path prefixes).
PRIVATE_HEADERS = """
openvdb/   : src/io/vdb_module/
assimp/    : src/mesh/assimp_module/
nifti      : src/io/
png.h      : src/io/
zlib.h     : src/io/
"""

# The front ends sit above every folder: they include the public headers
# (include/volsample/**) and their own folder's headers, never src/ internals.
FRONT_ENDS = ["cli", "python/src"]

# The page that shows the table (its "## Layering" section, rows "| `folder` | `a` `b` |",
# "nothing" or "everything above"): it must say what LAYERS says.
ARCHITECTURE_DOC = "docs/ARCHITECTURE.md"

# Trees in which no file may refer outside the repository or to the old spec.
REFERENCE_TREES = ["include", "src", "cli", "python", "tests", "docs"]
FORBIDDEN_REFERENCES = {
    "../shared": "a path outside the repository (data belongs to bench/ and examples/)",
    "spec/INTERFACE.md": "the old contract outside the repository; cite docs/INTERFACE.md",
}
# ---------------------------------------------------------------------------

import argparse
import os
import re
import sys

INCLUDE_RE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
SYSTEM_INCLUDE_RE = re.compile(r'^\s*#\s*include\s*<([^>]+)>')
SOURCE_SUFFIXES = (".h", ".hpp", ".hh", ".cpp", ".cc", ".cxx", ".inl", ".ipp")
SKIP_DIRS = {".git", "__pycache__", ".pytest_cache", "node_modules"}
SKIP_SUFFIXES = (".so", ".pyc", ".pyd", ".o", ".a", ".png", ".nrrd", ".gz", ".vdb", ".npy")


def parse_layers(text):
    """The table as {folder: (folders it may include, single headers it may include)}."""
    allowed = {}
    for number, raw in enumerate(text.strip().splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if ":" not in line:
            raise SystemExit(f"LAYERS line {number}: expected 'folder : folders', got {raw!r}")
        name, below = (part.strip() for part in line.split(":", 1))
        if name in allowed:
            raise SystemExit(f"LAYERS line {number}: {name} is listed twice")
        names = below.split()
        if names == ["*"]:
            names = list(allowed)
        folders, headers = {name}, set()
        for other in names:
            folder = other.split("/", 1)[0]
            if folder not in allowed:
                raise SystemExit(f"LAYERS line {number}: {name} may include {other}, "
                                 f"which is not listed above it (the table must be a layering)")
            (headers if "/" in other else folders).add(other)
        allowed[name] = (folders, headers)
    return allowed


def parse_known(text):
    """KNOWN_VIOLATIONS as {(file, included header): why}."""
    known = {}
    for raw in text.strip().splitlines():
        parts = raw.split(None, 2)
        if len(parts) >= 2:
            known[(parts[0], parts[1])] = parts[2] if len(parts) > 2 else ""
    return known


def describe(allowed_entry, layer):
    folders, headers = allowed_entry
    may = sorted(folders - {layer}) + sorted(headers)
    return ", ".join(may) if may else "nothing but itself"


def layer_of(relative_path):
    """The folder of a file under include/volsample/ or src/ ('' for a loose file)."""
    parts = relative_path.split("/")
    if parts[0] == "include" and len(parts) > 2 and parts[1] == "volsample":
        parts = parts[2:]
    elif parts[0] == "src":
        parts = parts[1:]
    else:
        return None
    return parts[0] if len(parts) > 1 else ""


def walk(root, top):
    base = os.path.join(root, top)
    for directory, dirs, files in os.walk(base):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.startswith("build"))
        for name in sorted(files):
            path = os.path.join(directory, name)
            yield os.path.relpath(path, root).replace(os.sep, "/")


def check_includes(root, allowed, known):
    problems, notes, seen = [], [], set()
    files = 0
    for top in ("include/volsample", "src"):
        for rel in walk(root, top):
            if not rel.endswith(SOURCE_SUFFIXES):
                continue
            files += 1
            layer = layer_of(rel)
            if layer == "":
                problems.append(f"{rel}:1: layering: a loose file; every file lives in one of "
                                f"the folders {', '.join(allowed)}")
                continue
            if layer not in allowed:
                problems.append(f"{rel}:1: layering: folder '{layer}' is not in the table "
                                f"(scripts/check-layering.py LAYERS, docs/ARCHITECTURE.md)")
                continue
            with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
                for number, line in enumerate(f, 1):
                    match = INCLUDE_RE.match(line)
                    if not match:
                        continue
                    target = match.group(1)
                    if target.startswith("volsample/"):
                        target_rel = "include/" + target
                    else:  # relative to the including file, e.g. an internal header in src/io/
                        target_rel = os.path.normpath(
                            os.path.join(os.path.dirname(rel), target)).replace(os.sep, "/")
                    target_layer = layer_of(target_rel)
                    folders, headers = allowed[layer]
                    if target_layer is None or target_layer == "":
                        problems.append(f"{rel}:{number}: layering: {layer} includes \"{target}\", "
                                        f"which is in no folder of the table")
                        continue
                    short = target_rel.split("/", 2)[2] if target_rel.startswith(
                        "include/volsample/") else target_rel.split("/", 1)[1]
                    if target_layer in folders or short in headers:
                        continue
                    message = (f"{rel}:{number}: layering: {layer} may not include {target_layer} "
                               f"(#include \"{target}\"; {layer} may include "
                               f"{describe(allowed[layer], layer)})")
                    key = (rel, target)
                    if key in known:
                        seen.add(key)
                        notes.append(f"{message} [known: {known[key]}]")
                    else:
                        problems.append(message)
    for key in sorted(set(known) - seen):
        notes.append(f"{key[0]}: stale KNOWN_VIOLATIONS entry (no longer includes {key[1]}): "
                     f"delete it from scripts/check-layering.py")
    return problems, notes, files


def check_private_headers(root):
    rules = [tuple(part.strip() for part in line.split(":", 1))
             for line in PRIVATE_HEADERS.strip().splitlines() if ":" in line]
    problems = []
    for top in ("include/volsample", "src"):
        for rel in walk(root, top):
            if not rel.endswith(SOURCE_SUFFIXES):
                continue
            with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
                for number, line in enumerate(f, 1):
                    match = SYSTEM_INCLUDE_RE.match(line)
                    if not match:
                        continue
                    for prefix, where in rules:
                        if match.group(1).startswith(prefix) and not rel.startswith(where):
                            problems.append(f"{rel}:{number}: layering: <{match.group(1)}> is "
                                            f"included only under {where}")
    return problems


def check_front_ends(root):
    problems = []
    for top in FRONT_ENDS:
        if not os.path.isdir(os.path.join(root, top)):
            continue
        for rel in walk(root, top):
            if not rel.endswith(SOURCE_SUFFIXES):
                continue
            with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
                for number, line in enumerate(f, 1):
                    match = INCLUDE_RE.match(line)
                    if not match or match.group(1).startswith("volsample/"):
                        continue
                    target = os.path.normpath(os.path.join(os.path.dirname(rel), match.group(1)))
                    if os.path.dirname(target.replace(os.sep, "/")) != os.path.dirname(rel):
                        problems.append(f"{rel}:{number}: layering: a front end includes "
                                        f"\"{match.group(1)}\" outside its folder; use the "
                                        f"public headers (\"volsample/...\")")
    return problems


def check_doc_table(root, allowed):
    """ARCHITECTURE_DOC's layering table against LAYERS."""
    path = os.path.join(root, ARCHITECTURE_DOC)
    if not os.path.exists(path):
        return [f"{ARCHITECTURE_DOC}:1: layering: missing (it states the layering)"]
    rows, in_section, first_line = {}, False, None
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if line.startswith("## "):
                in_section = line.strip() == "## Layering"
                continue
            match = re.match(r"^\|\s*`([a-z_]+)`\s*\|([^|]*)\|", line) if in_section else None
            if match:
                first_line = first_line or number
                rows[match.group(1)] = (number, match.group(2).strip())
    if not rows:
        return [f"{ARCHITECTURE_DOC}:1: layering: no table under '## Layering'"]
    problems = []
    order = list(allowed)
    for name in order:
        if name not in rows:
            problems.append(f"{ARCHITECTURE_DOC}:{first_line}: layering: the table lacks {name}")
            continue
        number, text = rows[name]
        below = order[:order.index(name)]
        if text == "everything above":
            said = set(below)
        elif text == "nothing":
            said = set()
        else:
            said = set(re.findall(r"`([^`]+)`", text))
        folders, headers = allowed[name]
        if said != (folders - {name}) | headers:
            problems.append(f"{ARCHITECTURE_DOC}:{number}: layering: the table says {name} may "
                            f"include {text!r}, the script's LAYERS says "
                            f"{describe(allowed[name], name)}")
    for name in rows:
        if name not in allowed:
            problems.append(f"{ARCHITECTURE_DOC}:{rows[name][0]}: layering: {name} is not in "
                            f"the script's LAYERS")
    if [n for n in rows if n in allowed] != [n for n in order if n in rows]:
        problems.append(f"{ARCHITECTURE_DOC}:{first_line}: layering: the table's order differs "
                        f"from LAYERS ({', '.join(order)})")
    return problems


def check_references(root):
    problems = []
    files = 0
    for top in REFERENCE_TREES:
        if not os.path.isdir(os.path.join(root, top)):
            continue
        for rel in walk(root, top):
            if rel.endswith(SKIP_SUFFIXES):
                continue
            files += 1
            with open(os.path.join(root, rel), "rb") as f:
                data = f.read()
            if b"\0" in data[:4096]:
                continue  # binary
            for number, line in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
                for needle, why in FORBIDDEN_REFERENCES.items():
                    if needle in line:
                        problems.append(f"{rel}:{number}: reference: '{needle}': {why}")
    return problems, files


def run_checks(root, known_text=KNOWN_VIOLATIONS):
    """Every check on the tree at root: (layering problems, reference problems, notes, counts)."""
    allowed = parse_layers(LAYERS)
    include_problems, notes, sources = check_includes(root, allowed, parse_known(known_text))
    include_problems += check_private_headers(root) + check_front_ends(root)
    include_problems += check_doc_table(root, allowed)
    reference_problems, scanned = check_references(root)
    return include_problems, reference_problems, notes, (sources, scanned)


def doc_table():
    """The layering table as docs/ARCHITECTURE.md writes it, from LAYERS."""
    allowed = parse_layers(LAYERS)
    lines = ["## Layering", "", "| folder | may include |", "|---|---|"]
    for name, (folders, headers) in allowed.items():
        below = list(allowed)[:list(allowed).index(name)]
        may = sorted(folders - {name}) + sorted(headers)
        text = ("nothing" if not may else "everything above" if set(may) == set(below)
                and len(below) > 1 else " ".join(f"`{m}`" for m in may))
        lines.append(f"| `{name}` | {text} |")
    return "\n".join(lines) + "\n"


def self_test():
    """The checks on a small made-up tree: each planted violation must be found, and
    nothing else. Returns the number of failures (printed)."""
    import tempfile
    planted = {  # file: (text, the part of the expected message)
        "include/volsample/core/a.h": ('#include "volsample/scene/s.h"\n',
                                       "core may not include scene"),
        "src/io/b.cpp": ('#include "volsample/voxelize/voxel_sink.h"\n'
                         '#include "volsample/voxelize/voxelizer.h"\n',
                         "io may not include voxelize"),
        "src/loose.cpp": ("", "a loose file"),
        "src/newthing/c.cpp": ("", "folder 'newthing' is not in the table"),
        "src/core/d.cpp": ("#include <openvdb/openvdb.h>\n",
                           "<openvdb/openvdb.h> is included only"),
        "src/io/w.cpp": ("#include <openvdb/io/File.h>\n",  # the library, not the module
                         "<openvdb/io/File.h> is included only"),
        "cli/e.cpp": ('#include "../src/io/x.h"\n', "a front end includes"),
        "docs/f.md": ("see ../shared/data\n", "'../shared'"),
        "tests/g.cpp": ("// spec/INTERFACE.md\n", "'spec/INTERFACE.md'"),
        "src/models/h.cpp": ('#include "volsample/sampled/field.h"\n', None),  # known: a note
    }
    clean = {
        "include/volsample/models/m.h": ('#include "volsample/filters/f.h"\n'
                                         '#include "volsample/core/c.h"\n'),
        "src/render/r.cpp": '#include "volsample/scene/s.h"\n#include "internal.h"\n',
        "src/io/vdb_module/v.cpp": "#include <openvdb/openvdb.h>\n",
        "python/src/p.cpp": '#include "volsample/core/grid.h"\n#include "py_args.h"\n',
        "docs/INTERFACE.md": "Cite docs/INTERFACE.md.\n",
        "docs/ARCHITECTURE.md": doc_table(),
    }
    failures = 0
    with tempfile.TemporaryDirectory() as root:
        def write(files):
            for rel, text in files.items():
                os.makedirs(os.path.dirname(os.path.join(root, rel)), exist_ok=True)
                with open(os.path.join(root, rel), "w", encoding="utf-8") as f:
                    f.write(text)
        write(clean)
        found = run_checks(root, known_text="")
        if found[0] or found[1]:
            failures += 1
            print("self-test: a clean tree gave:", *(found[0] + found[1]), sep="\n  ")
        write({rel: text for rel, (text, _) in planted.items()})
        known = "src/models/h.cpp volsample/sampled/field.h planted\nsrc/x.cpp volsample/y.h gone\n"
        layering, references, notes, _ = run_checks(root, known_text=known)
        problems = layering + references
        for rel, (_, expected) in planted.items():
            hits = [p for p in problems if p.startswith(rel + ":") and expected and expected in p]
            if expected and not hits:
                failures += 1
                print(f"self-test: {rel}: expected a problem with {expected!r}")
        unexpected = [p for p in problems
                      if not any(p.startswith(rel + ":") and exp and exp in p
                                 for rel, (_, exp) in planted.items())]
        for p in unexpected:
            failures += 1
            print(f"self-test: unexpected problem: {p}")
        if not any("src/models/h.cpp" in n and "[known: planted]" in n for n in notes):
            failures += 1
            print("self-test: the known violation is not reported as a note")
        if not any("stale" in n and "src/x.cpp" in n for n in notes):
            failures += 1
            print("self-test: the stale KNOWN_VIOLATIONS entry is not reported")
        with open(os.path.join(root, "docs/ARCHITECTURE.md"), "w", encoding="utf-8") as f:
            f.write(doc_table().replace("| `io` |", "| `io` | `scene` |", 1))
        if not any("ARCHITECTURE.md" in p and "table says io" in p for p in run_checks(root)[0]):
            failures += 1
            print("self-test: a doc table that differs from LAYERS is not reported")
    print(f"check-layering self-test: {'passed' if not failures else f'{failures} failure(s)'}")
    return failures


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    parser.add_argument("--root", default=os.path.dirname(here),
                        help="repository root (default: the folder above scripts/)")
    parser.add_argument("--quiet", action="store_true", help="print only violations")
    parser.add_argument("--self-test", action="store_true",
                        help="first check the checks on a made-up tree with planted violations")
    args = parser.parse_args()
    if args.self_test and self_test():
        return 1
    include_problems, reference_problems, notes, (sources, scanned) = run_checks(args.root)
    if not args.quiet:
        for note in notes:
            print(f"note: {note}")
    problems = include_problems + reference_problems
    for problem in problems:
        print(problem)
    if not args.quiet or problems:
        print(f"check-layering: {sources} library sources, {scanned} files scanned for "
              f"references: {len(include_problems)} layering and {len(reference_problems)} "
              f"reference violation(s), {len(notes)} note(s)",
              file=sys.stderr if problems else sys.stdout)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
