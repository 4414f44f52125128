#!/usr/bin/env python3
"""Checks every #include of cellmate/, apps/, bench/ and tests/ against the tables of docs/layers.md.

Usage: check_includes.py REPO_ROOT [FILE...]   (FILE...: check only these, paths relative to REPO_ROOT)
Prints one `file:line: message` per include that breaks the rules, or per file in no layer, and exits 1 if there
is any; exits 0 and prints a one-line summary otherwise. Exit 2: the tables cannot be read.
"""
import os
import re
import sys

SCANNED = ("cellmate", "apps", "bench", "tests")
SOURCE_EXT = (".hpp", ".cpp", ".h")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def parse_tables(path):
    """The two tables of docs/layers.md: {layer: (directory, allowed set)} and [(prefix, allowed set)]."""
    layers, third_party, section = {}, [], None
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("## "):
                section = line[3:].strip().lower()
                continue
            if not line.startswith("|") or line.startswith("| ---"):
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if cells[0] in ("layer", "header"):
                continue
            allowed = {a.strip() for a in cells[2 if section == "layers" else 1].split(",") if a.strip()}
            if section == "layers":
                layers[cells[0]] = (cells[1], allowed)
            elif section == "third-party headers":
                third_party.append((cells[0].strip("`"), allowed))
    if not layers or not third_party:
        print(f"{path}: no 'Layers' or 'Third-party headers' table", file=sys.stderr)
        sys.exit(2)
    return layers, third_party


def layer_of(rel, layers):
    """The layer whose directory holds `rel` (longest directory wins), or None."""
    best = None
    for name, (directory, _) in layers.items():
        if rel.startswith(directory + "/") and (best is None or len(directory) > len(layers[best][0])):
            best = name
    return best


def library_layers(layers):
    return {n for n, (d, _) in layers.items() if d.startswith("cellmate/")}


def may_include(layer, target, layers):
    if layer == target:
        return True
    allowed = layers[layer][1]
    return target in allowed or ("*" in allowed and target in library_layers(layers))


def check_header(layer, header, third_party, layers):
    """None when `layer` may include the non-repository header, else the reason."""
    if "/" not in header and "." not in header:
        return None  # the C++ standard library
    for prefix, allowed in third_party:
        if header == prefix or (prefix.endswith("/") and header.startswith(prefix)):
            if layer in allowed or "*" in allowed:
                return None
            return f"<{header}> is allowed only in {', '.join(sorted(allowed))} (docs/layers.md), not in {layer}"
    return f"<{header}> is in no row of docs/layers.md's third-party table"


def check_file(root, rel, layers, third_party):
    problems = []
    layer = layer_of(rel, layers)
    if layer is None:
        return [f"{rel}:1: this directory is in no layer of docs/layers.md"]
    with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            kind, header = m.groups()
            target_rel = None
            if kind == '"':  # a repository file: relative to the includer, else to the root
                for base in (os.path.dirname(rel), ""):
                    candidate = os.path.normpath(os.path.join(base, header))
                    if os.path.isfile(os.path.join(root, candidate)):
                        target_rel = candidate.replace(os.sep, "/")
                        break
            if target_rel is not None:
                target = layer_of(target_rel, layers)
                if target is None:
                    problems.append(f"{rel}:{number}: \"{header}\" is in no layer of docs/layers.md")
                elif not may_include(layer, target, layers):
                    allowed = ", ".join(sorted(layers[layer][1])) or "nothing else"
                    problems.append(
                        f"{rel}:{number}: {layer} may not include {target} (\"{header}\"); it may include: {allowed}")
            else:
                if header.startswith("cellmate/"):
                    problems.append(f"{rel}:{number}: \"{header}\" does not exist")
                    continue
                why = check_header(layer, header, third_party, layers)
                if why:
                    problems.append(f"{rel}:{number}: {why}")
    return problems


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = argv[1]
    layers, third_party = parse_tables(os.path.join(root, "docs", "layers.md"))
    files = argv[2:]
    if not files:
        for top in SCANNED:
            for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
                dirnames[:] = sorted(d for d in dirnames if not d.startswith(".") and d != "node_modules")
                for name in sorted(filenames):
                    if name.endswith(SOURCE_EXT):
                        files.append(os.path.relpath(os.path.join(dirpath, name), root).replace(os.sep, "/"))
    problems = []
    for rel in files:
        problems += check_file(root, rel, layers, third_party)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} include-rule violation(s) in {len(files)} files (rules: docs/layers.md)")
        return 1
    print(f"include rules hold in {len(files)} files ({len(layers)} layers, docs/layers.md)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
