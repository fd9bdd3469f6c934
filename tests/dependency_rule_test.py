#!/usr/bin/env python3
"""The module dependency rule, checked from the sources and the CMake files.

Rule (ARCHITECTURE.md): the libraries of tracking/, synth/, sim/ and compare/ depend on core/
only; core/ depends on no other module. The one documented exception: compare/dem_cases.cc
includes sim/dem_figures.h and splash_compare links splash_sim PRIVATE, to draw the sweep's
profile figures. tools/ and python/ sit on top and may use every module.

What is read:
  - each library's sources: the .cc files named in its add_library(...) and target_sources(...)
    in MODULE/CMakeLists.txt,
    their .h files, and every header of the module they include (transitively). Test sources
    (foo_test.cc, *_validation.cc and the test helpers only they include) are not library code;
  - every #include "dir/file.h" of those files: dir must be the module itself or core;
  - target_link_libraries(splash_MODULE ...): no splash_* library but splash_core.

Usage: dependency_rule_test.py SOURCE_DIR      exit 0 when the rule holds, 1 with one line per
                                               violation (FILE:LINE or CMakeLists line)
       dependency_rule_test.py --self-test     checks that a tree breaking the rule is caught
"""
import pathlib
import re
import sys
import tempfile

MODULES = ["core", "tracking", "synth", "sim", "compare"]
# (module, including file, included module) pairs that the rule allows, with the reason.
ALLOWED_INCLUDES = {("compare", "compare/dem_cases.cc", "sim")}  # the sweep's profile figures
ALLOWED_LINKS = {("compare", "splash_sim")}  # PRIVATE, for the same figures

INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/([^"]+)"')


def cmake_call(text, command, first_arg):
    """The argument text of `command(first_arg ...)` calls in a CMake file, with their line."""
    out = []
    for m in re.finditer(r"\b%s\s*\(\s*%s\b([^)]*)\)" % (command, re.escape(first_arg)), text):
        out.append((text.count("\n", 0, m.start()) + 1, m.group(1)))
    return out


def library_files(root, module):
    """The library's sources and the module headers they reach, as paths relative to root."""
    cmake = root / module / "CMakeLists.txt"
    text = re.sub(r"#.*", "", cmake.read_text())
    files = set()
    calls = cmake_call(text, "add_library", "splash_" + module)
    calls += cmake_call(text, "target_sources", "splash_" + module)
    for _, args in calls:
        for tok in args.split():
            if tok.endswith(".cc") and not tok.startswith("$"):
                files.add(f"{module}/{tok}")
                h = f"{module}/{tok[:-3]}.h"
                if (root / h).exists():
                    files.add(h)
    todo = list(files)
    while todo:
        f = todo.pop()
        for line in (root / f).read_text(errors="replace").splitlines():
            m = INCLUDE.match(line)
            if m and m.group(1) == module:
                inc = f"{module}/{m.group(2)}"
                if inc not in files and (root / inc).exists():
                    files.add(inc)
                    todo.append(inc)
    return sorted(files)


def check(root):
    root = pathlib.Path(root)
    problems = []
    for module in MODULES:
        if not (root / module / "CMakeLists.txt").exists():
            continue
        libs = library_files(root, module)
        if not libs:
            problems.append(f"{module}/CMakeLists.txt: no add_library(splash_{module} ...) found")
        for f in libs:
            for n, line in enumerate((root / f).read_text(errors="replace").splitlines(), 1):
                m = INCLUDE.match(line)
                if not m or m.group(1) not in MODULES:
                    continue
                dep = m.group(1)
                if dep in (module, "core") or (module, f, dep) in ALLOWED_INCLUDES:
                    continue
                if module == "core":
                    problems.append(f"{f}:{n}: core/ includes {m.group(1)}/{m.group(2)}")
                else:
                    problems.append(f"{f}:{n}: {module}/ includes {dep}/{m.group(2)} "
                                    f"(allowed: {module}/ and core/)")
        text = re.sub(r"#.*", "", (root / module / "CMakeLists.txt").read_text())
        for line, args in cmake_call(text, "target_link_libraries", "splash_" + module):
            for lib in re.findall(r"\bsplash_[a-z_]+\b", args):
                if lib == "splash_core" and module != "core":
                    continue
                if (module, lib) in ALLOWED_LINKS:
                    continue
                problems.append(f"{module}/CMakeLists.txt:{line}: splash_{module} links {lib}")
    return problems


def self_test():
    with tempfile.TemporaryDirectory() as d:
        root = pathlib.Path(d)
        for m in ["core", "sim", "tracking"]:
            (root / m).mkdir()
        (root / "core/CMakeLists.txt").write_text("add_library(splash_core STATIC a.cc)\n")
        (root / "core/a.cc").write_text('#include "core/a.h"\n')
        (root / "core/a.h").write_text("#pragma once\n")
        (root / "sim/CMakeLists.txt").write_text(
            "add_library(splash_sim STATIC s.cc)\ntarget_link_libraries(splash_sim PUBLIC splash_core)\n")
        (root / "sim/s.cc").write_text('#include "sim/s.h"\n#include "core/a.h"\n')
        (root / "sim/s.h").write_text("#pragma once\n")
        (root / "tracking/CMakeLists.txt").write_text(
            "add_library(splash_tracking STATIC t.cc)\n"
            "target_link_libraries(splash_tracking PUBLIC splash_core PRIVATE splash_sim)\n"
            "target_sources(splash_tracking PRIVATE u.cc)\n"
            "splash_add_module_test(tracking t_test.cc)\n")
        (root / "tracking/u.cc").write_text('#include "core/a.h"\n\n#include "sim/s.h"\n')
        (root / "tracking/t.cc").write_text('#include "tracking/t.h"\n')
        (root / "tracking/t.h").write_text('#pragma once\n#include "tracking/inner.h"\n')
        (root / "tracking/inner.h").write_text('#pragma once\n#include "sim/s.h"\n')
        (root / "tracking/t_test.cc").write_text('#include "sim/s.h"\n')  # tests may
        found = check(root)
        expected = ["tracking/inner.h:2: tracking/ includes sim/s.h (allowed: tracking/ and core/)",
                    "tracking/u.cc:3: tracking/ includes sim/s.h (allowed: tracking/ and core/)",
                    "tracking/CMakeLists.txt:2: splash_tracking links splash_sim"]
        if found != expected:
            print("self-test failed: expected", expected, "got", found)
            return 1
        (root / "tracking/inner.h").write_text("#pragma once\n")
        (root / "tracking/u.cc").write_text('#include "core/a.h"\n')
        (root / "tracking/CMakeLists.txt").write_text(
            "add_library(splash_tracking STATIC t.cc)\n"
            "target_link_libraries(splash_tracking PUBLIC splash_core)\n")
        if check(root):
            print("self-test failed: a clean tree reported", check(root))
            return 1
    print("self-test: a header two includes deep, a target_sources file and a CMake link are caught; a clean tree passes")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    problems = check(sys.argv[1])
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} violation(s) of the dependency rule (see ARCHITECTURE.md)")
        return 1
    counted = {m: len(library_files(pathlib.Path(sys.argv[1]), m)) for m in MODULES
               if (pathlib.Path(sys.argv[1]) / m / "CMakeLists.txt").exists()}
    print("dependency rule holds:", ", ".join(f"{m} ({n} files)" for m, n in counted.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
