#!/usr/bin/python3
"""Fails when a source or header includes a layer it does not link.

  scripts/check_layers.py [--root DIR]

Scans DIR/src/<layer>/ and DIR/include/robodance/<layer>/ (DIR: the checkout)
for #include "robodance/<layer>/..." and for relative includes that resolve
into another layer's folder, and prints one line per offence:

  src/robot/x.cpp includes robodance/dance/y.hpp: robot may not include dance

Exit status 1 when there is one, 0 otherwise. A layer's folder that the table
below does not know is an offence too, so a new layer gets its place here.
"""
import argparse
import os
import re
import sys

# What each layer links (target_link_libraries of robodance_layer(NAME DEPS ...)
# in src/CMakeLists.txt, and robodance_all for the command): the one written
# record of the layering. A layer may include itself and what it links,
# directly or through another layer. The build catches an upward include only
# when it fails to link; this catches it when it compiles (a header-only use,
# or one whose library happens to be linked by the program). When the
# checkout's src/CMakeLists.txt is there, the table is compared with it.
LINKS = {
    "util": [],
    "audio": ["util"],
    "beat": ["audio"],
    "robot": ["util"],
    "learn": ["robot"],
    "dance": ["beat", "learn"],
    # Optional backends (MuJoCo, ROS): their own libraries on top of robot.
    "robot_mujoco": ["robot"],
    "render": ["dance", "robot_mujoco"],
    "robot_ros": ["robot"],
    "sim_robot": ["robot_ros"],
    "cli": ["util", "audio", "beat", "robot", "learn", "dance", "robot_mujoco", "render", "robot_ros", "sim_robot"],
}
# include/robodance/*.hpp (error.hpp, units.hpp, the generated version.hpp)
# are shared by every layer: they count as util's, which every layer links.
TOP_LEVEL = "util"
SOURCE_SUFFIXES = (".cpp", ".cc", ".hpp", ".h")
INCLUDE = re.compile(r'^\s*#\s*include\s*(?:"([^"]+)"|<(robodance/[^>]+)>)')


def reachable(layer):
    seen, todo = set(), [layer]
    while todo:
        for dep in LINKS[todo.pop()]:
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return seen | {layer}


def layer_of(rel):
    """The layer of a path relative to the root, '' outside src/ and include/, None for an unknown folder."""
    parts = rel.replace(os.sep, "/").split("/")
    if parts[0] == "src" and len(parts) > 2:
        return parts[1] if parts[1] in LINKS else None
    if parts[:2] == ["include", "robodance"] and len(parts) > 2:
        if len(parts) == 3:
            return TOP_LEVEL
        return parts[2] if parts[2] in LINKS else None
    return ""


def included_layer(root, rel_file, name):
    """The layer an include names, or '' for anything outside the layers (system, generated, third-party)."""
    if name.startswith("robodance/"):
        parts = name.split("/")
        if len(parts) == 2:
            return TOP_LEVEL
        return parts[1] if parts[1] in LINKS else None
    # Quoted includes are looked up beside the file, then in the include
    # directories every layer has: src/ (private) and include/.
    for base in (os.path.dirname(rel_file), "src", "include"):
        candidate = os.path.normpath(os.path.join(base, name))
        if not candidate.startswith("..") and os.path.isfile(os.path.join(root, candidate)):
            return layer_of(candidate)
    return ""


def check_table(root):
    """Offences where src/CMakeLists.txt links differently from LINKS (skipped without the file)."""
    path = os.path.join(root, "src", "CMakeLists.txt")
    if not os.path.isfile(path):
        return []
    text = re.sub(r"#.*", "", open(path, encoding="utf-8").read())
    problems = []
    for args in re.findall(r"robodance_layer\(([^)]*)\)", text):
        words = args.split()
        name = words[0]
        linked = sorted(w[len("robodance_"):] for w in words[1:] if w.startswith("robodance_"))
        if name not in LINKS:
            problems.append(f"src/CMakeLists.txt: layer {name} is not in scripts/check_layers.py's table")
        elif linked != sorted(LINKS[name]):
            problems.append(f"src/CMakeLists.txt: {name} links {', '.join(linked) or 'no layer'}; "
                            f"scripts/check_layers.py says {', '.join(LINKS[name]) or 'no layer'}")
    return problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        help="the checkout to scan (default: this script's)")
    root = parser.parse_args().root
    problems = check_table(root)
    for top in ("src", "include"):
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames.sort()
            for filename in sorted(filenames):
                if not filename.endswith(SOURCE_SUFFIXES):
                    continue
                rel = os.path.relpath(os.path.join(dirpath, filename), root).replace(os.sep, "/")
                layer = layer_of(rel)
                if layer is None:
                    problems.append(f"{rel}: not in a known layer's folder (add the layer to scripts/check_layers.py)")
                    continue
                if not layer:
                    continue  # e.g. src/CMakeLists.txt's neighbours outside a layer
                allowed = reachable(layer)
                with open(os.path.join(dirpath, filename), encoding="utf-8", errors="replace") as f:
                    for line in f:
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        name = m.group(1) or m.group(2)
                        target = included_layer(root, rel, name)
                        if target is None:
                            problems.append(f"{rel} includes {name}: not a known layer")
                        elif target and target not in allowed:
                            problems.append(f"{rel} includes {name}: {layer} may not include {target}")
    for p in problems:
        print(p)
    if problems:
        print(f"check_layers: {len(problems)} offence(s)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
