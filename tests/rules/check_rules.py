#!/usr/bin/env python3
"""The rules docs/architecture.md states about the code, checked.

    check_rules.py REPO RULE

RULE is one of
    layers       a folder includes only what is below it (the table "What a
                 file may include"), library headers only where allowed
    model-names  no solver, mesh or task code tests an effect's name: the
                 registered names (solver/effect_registry.cc) are compared
                 with a string nowhere outside solver/effects/ and the registry
    functions    no function in the code (kernels/, monte_carlo/, meshes/,
                 solver/, app/) longer than 120
                 lines, except those in LONG_FUNCTIONS (which may not grow,
                 and leave the list when they are split)
    comments     no comment in the code carries history: a date or a commit
                 hash (history goes in commit messages and docs/)
    format       every source file is as clang-format (.clang-format) writes it
    dimensions   meshes/ and solver/ are dimension-generic (template <int dim>):
                 a d = 2 name (Vec2, Mat2, X<2>) outside an explicit
                 instantiation appears only in the files DIMENSION_SPECIFIC
                 lists, never more often than it lists

Prints one line per violation and exits 1 if there is any.
"""
import os
import re
import shutil
import subprocess
import sys

# The layers, lowest first: a layer may include its own headers and those of
# the layers it names.
PROJECT_LAYERS = {
    "kernels": {"kernels"},
    "monte_carlo": {"kernels", "monte_carlo"},
    "meshes": {"kernels", "meshes"},
    "solver": {"kernels", "meshes", "solver"},
    "app": {"kernels", "monte_carlo", "meshes", "solver", "app"},
    "python": {"kernels", "monte_carlo", "meshes", "solver", "app", "python"},
}
PROJECT = set(PROJECT_LAYERS)

# Library headers (prefixes of the path inside <>) each layer may include,
# beyond the C++ standard library; and headers that only one file may use.
POSIX = ("unistd.h", "pthread.h", "sys/")
LIBRARIES = {
    "kernels": ("boost/", "gsl/"),
    "monte_carlo": ("Random123/", "fftw3.h", "nlohmann/") + POSIX,
    "meshes": ("deal.II/",),
    "solver": ("deal.II/", "arkode/", "suitesparse/", "petscsys.h", "unistd.h"),
    "app": ("deal.II/", "nlohmann/", "sundials/sundials_config.h", "petscversion.h") + POSIX,
    "python": ("deal.II/base/", "pybind11/"),
}
ONLY_IN = {
    "suitesparse/umfpack.h": "solver/sparse_lu.cc",
    "suitesparse/cholmod.h": "solver/sparse_cholesky.cc",
    "arkode/": "solver/time_integrator.cc",
    # PETSc's initialisation outside mpirun and BoomerAMG's options
    "petscsys.h": "solver/iterative_solver.cc",
    "deal.II/base/mpi.h": "app/parallel.cc",
    # the version macros granbath reports (--version, summary.json provenance)
    "sundials/sundials_config.h": "app/provenance.cc",
    "petscversion.h": "app/provenance.cc",
}

# Functions over the limit today, with their length: each may not grow, and
# the list only shrinks (docs/architecture.md, "Code habits").
FUNCTION_LIMIT = 120
LONG_FUNCTIONS = {
}

SOURCE = re.compile(r".*\.(cc|h)$")

# The d = 2 parts of meshes/ and solver/ (docs/architecture.md, "Dimensions"):
# each file's count of d = 2 names outside explicit instantiations, and why.
# A count may not grow; a file made generic leaves the list.
DIMENSION_SPECIFIC = {
    "solver/jump_assembly.h": (5, "the polar rule of the jump kernel, d = 2"),
    "solver/jump_assembly.cc": (24, "the polar rule of the jump kernel, d = 2"),
    "solver/correlation.h": (1, "fe_plane_marginal_values: the (V_x, V_y) plane of the Monte Carlo's histogram"),
    "solver/correlation.cc": (4, "fe_plane_marginal_values: the (V_x, V_y) plane of the Monte Carlo's histogram"),
    "solver/effect.h": (2, "the d = 2 names the d = 2 effects use"),
    "solver/effect_registry.h": (1, "the effects' d = 2 factories"),
    "solver/effect_registry.cc": (12, "the effects' d = 2 factories"),
    "solver/fokker_planck.cc": (1, "scene_effect_properties: the d = 2 branch of its dispatch"),
}


def sources(repo, folders):
    for folder in folders:
        for d, _, files in os.walk(os.path.join(repo, folder)):
            for f in sorted(files):
                if SOURCE.match(f):
                    path = os.path.join(d, f)
                    yield os.path.relpath(path, repo), open(path).read()


def strip_comments_and_strings(src):
    """The source with comments and string contents blanked (newlines kept)."""
    out, i, n = [], 0, len(src)
    while i < n:
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
        elif src.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', src[i:])
            j = src.find(")" + m.group(1) + '"', i) + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
        elif src[i] in "\"'":
            q, j = src[i], i + 1
            while j < n and src[j] != q:
                j += 2 if src[j] == "\\" else 1
            out.append(q + re.sub(r"[^\n]", " ", src[i + 1:j]) + q)
            i = j + 1
        else:
            out.append(src[i])
            i += 1
    return "".join(out)


def comments(src):
    """(line, text) of every comment."""
    found, i, n = [], 0, len(src)
    while i < n:
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            found.append((src.count("\n", 0, i) + 1, src[i:j]))
            i = j
        elif src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            found.append((src.count("\n", 0, i) + 1, src[i:j]))
            i = j
        elif src[i] in "\"'":
            q, j = src[i], i + 1
            while j < n and src[j] != q and src[j] != "\n":
                j += 2 if src[j] == "\\" else 1
            i = j + 1
        else:
            i += 1
    return found


def check_layers(repo):
    bad = []
    for path, src in sources(repo, PROJECT_LAYERS):
        layer = path.split(os.sep)[0]
        for k, line in enumerate(src.splitlines(), 1):
            m = re.match(r'\s*#\s*include\s*([<"])([^>"]+)[>"]', line)
            if not m or m.group(1) == '"':
                continue  # "x.h": the file's own folder
            header = m.group(2)
            top = header.split("/")[0]
            where = f"{path}:{k}: #include <{header}>"
            if top in PROJECT:
                if top not in PROJECT_LAYERS[layer]:
                    bad.append(f"{where}: {layer}/ may include only "
                               f"{', '.join(sorted(PROJECT_LAYERS[layer]))}")
                continue
            for prefix, owner in ONLY_IN.items():
                if header.startswith(prefix) and path != owner:
                    bad.append(f"{where}: only {owner} may include it")
            if "/" not in header and not header.endswith(".h"):
                continue  # the C++ standard library
            if not header.startswith(LIBRARIES[layer]):
                bad.append(f"{where}: not a library {layer}/ may use "
                           f"({', '.join(LIBRARIES[layer])})")
    return bad


def registered_models(repo):
    src = open(os.path.join(repo, "solver", "effect_registry.cc")).read()
    names = re.findall(r'^\s*\{"([a-z][a-z-]*)",', src, re.M)
    if not names:
        sys.exit("check_rules: no effect names found in solver/effect_registry.cc")
    return names


def check_model_names(repo):
    names = "|".join(re.escape(n) for n in registered_models(repo))
    test = re.compile(r'(==|!=)\s*"(%s)"|"(%s)"\s*(==|!=)|\b(find|compare|starts_with)'
                      r'\s*\(\s*"(%s)"' % (names, names, names))
    bad = []
    for path, src in sources(repo, ["kernels", "monte_carlo", "meshes", "solver", "app", "python"]):
        if path.startswith(os.path.join("solver", "effects")) or \
                path == os.path.join("solver", "effect_registry.cc"):
            continue
        code = strip_comments_and_strings_keep_literals(src)
        for k, line in enumerate(code.splitlines(), 1):
            m = test.search(line)
            if m:
                bad.append(f"{path}:{k}: tests an effect's name ({m.group(0).strip()}); "
                           "declare a property in EffectProperties instead")
    return bad


def strip_comments_and_strings_keep_literals(src):
    """The source with comments blanked, string literals kept."""
    out, last = [], 0
    for line, text in comments(src):
        start = src.find(text, last)
        out.append(src[last:start])
        out.append(re.sub(r"[^\n]", " ", text))
        last = start + len(text)
    out.append(src[last:])
    return "".join(out)


def functions(src):
    """(name, first line, last line) of every function body in src."""
    s = strip_comments_and_strings(src)
    found, stack, last = [], [], 0
    for i, c in enumerate(s):
        if c == "{":
            header = " ".join(s[last:i].split())
            inside = any(isinstance(k, tuple) or k == "block" for k in stack)
            if inside:
                kind = "block"
            elif re.search(r"\b(namespace|extern)\b", header) and "(" not in header:
                kind = "namespace"
            elif re.search(r"\b(class|struct|union|enum)\b[^()]*$", header):
                kind = "class"
            elif "(" in header and not re.search(r"=\s*$", header) and \
                    not header.endswith(","):
                kind = "function"
            else:
                kind = "block"
            if kind == "function":
                names = re.findall(r"([A-Za-z_~][\w:~]*)\s*\(", header)
                segment = s[last:i]
                start = s.count("\n", 0, last + len(segment) - len(segment.lstrip())) + 1
                stack.append((names[0] if names else header[:40], start))
            else:
                stack.append(kind)
            last = i + 1
        elif c == "}":
            if stack:
                k = stack.pop()
                if isinstance(k, tuple):
                    found.append((k[0], k[1], s.count("\n", 0, i) + 1))
            last = i + 1
        elif c == ";":
            if not stack or stack[-1] in ("namespace", "class"):
                last = i + 1
        elif c == ":" and stack and stack[-1] == "class":
            if re.search(r"\b(public|private|protected)\s*$", s[last:i]):
                last = i + 1
    return found


def check_functions(repo):
    bad, seen = [], set()
    for path, src in sources(repo, ["kernels", "monte_carlo", "meshes", "solver", "app", "python"]):
        if not path.endswith(".cc"):
            continue
        for name, first, end in functions(src):
            n = end - first + 1
            key = f"{path}:{name}"
            if key in LONG_FUNCTIONS:
                seen.add(key)
                if n > LONG_FUNCTIONS[key]:
                    bad.append(f"{path}:{first}: {name} grew to {n} lines (listed at "
                               f"{LONG_FUNCTIONS[key]}); split it into named steps")
                elif n <= FUNCTION_LIMIT:
                    bad.append(f"{path}:{first}: {name} is {n} lines now: remove it "
                               "from LONG_FUNCTIONS in tests/rules/check_rules.py")
            elif n > FUNCTION_LIMIT:
                bad.append(f"{path}:{first}: {name} is {n} lines, more than "
                           f"{FUNCTION_LIMIT}; split it into named steps")
    for key in sorted(set(LONG_FUNCTIONS) - seen):
        bad.append(f"{key}: listed in LONG_FUNCTIONS but not found: remove it")
    return bad


DATE = re.compile(r"\b20\d\d-[01]\d-[0-3]\d\b")
# A short hash as commit messages cite them (7 to 10 hex digits, letters and
# digits both); longer words are data, e.g. a known-answer vector.
HASH = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,10}\b")


def check_comments(repo):
    bad = []
    for path, src in sources(repo, list(PROJECT_LAYERS) + ["tests", "bench"]):
        for line, text in comments(src):
            for what, pattern in (("a date", DATE), ("a commit hash", HASH)):
                m = pattern.search(text)
                if m:
                    bad.append(f"{path}:{line}: a comment with {what} ({m.group(0)}): "
                               "history goes in commit messages and docs/")
    return bad


def check_format(repo):
    tool = shutil.which("clang-format")
    if tool is None:
        return ["clang-format is not installed (bash scripts/install-deps.sh installs it)"]
    bad = []
    for path, _ in sources(repo, list(PROJECT_LAYERS) + ["tests", "bench"]):
        r = subprocess.run([tool, "--dry-run", "--Werror", path], cwd=repo,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if r.returncode != 0:
            bad.append(f"{path}: not as clang-format writes it; run clang-format -i {path}")
    return bad


EXPLICIT_INSTANTIATION = re.compile(r"^\s*template\s+(?!<)[^;{]*;", re.M)
TWO_D_NAME = re.compile(r"\b(Vec2|Mat2)\b|<\s*2\s*>")


def check_dimensions(repo):
    bad = []
    seen = set()
    for path, src in sources(repo, ["meshes", "solver"]):
        code = strip_comments_and_strings(src)
        code = EXPLICIT_INSTANTIATION.sub(lambda m: "\n" * m.group(0).count("\n"), code)
        lines = [code.count("\n", 0, m.start()) + 1 for m in TWO_D_NAME.finditer(code)]
        allowed = DIMENSION_SPECIFIC.get(path, (0, ""))[0]
        if lines:
            seen.add(path)
        if len(lines) > allowed:
            where = ", ".join(str(n) for n in lines[:8])
            bad.append(f"{path}: {len(lines)} d = 2 names (lines {where}), "
                       f"{allowed} allowed; write it as template <int dim> "
                       "(docs/architecture.md, \"Dimensions\")")
        elif len(lines) < allowed:
            bad.append(f"{path}: {len(lines)} d = 2 names, {allowed} listed in "
                       "DIMENSION_SPECIFIC: lower its count (or remove it)")
    for path in sorted(set(DIMENSION_SPECIFIC) - seen):
        bad.append(f"{path}: listed in DIMENSION_SPECIFIC but generic or gone: remove it")
    return bad


RULES = {
    "layers": check_layers,
    "model-names": check_model_names,
    "functions": check_functions,
    "comments": check_comments,
    "format": check_format,
    "dimensions": check_dimensions,
}


def main():
    if len(sys.argv) != 3 or sys.argv[2] not in RULES:
        sys.exit(f"usage: check_rules.py REPO {'|'.join(RULES)}")
    bad = RULES[sys.argv[2]](sys.argv[1])
    for b in bad:
        print(b)
    print(f"{sys.argv[2]}: {len(bad)} violation{'s' if len(bad) != 1 else ''}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
