#!/usr/bin/env python3
"""The layer check: an #include in src/ may only point down the module picture
(docs/architecture.md; the DEPENDS of each src/<module>/CMakeLists.txt), and
never into another module's detail/ folder.
Prints one line per offending include (file:line: what and why) and exits 1
if there is any.

    scripts/layer-check.py [SRC_DIR]
"""
import os, re, sys

MODULE = re.compile(r'vt_module\(\s*(\w+)(.*?)\)', re.S)


def allowed_modules(src):
    """Each module and the modules it may include besides itself: the
    transitive closure of the DEPENDS of its vt_module() in
    src/<module>/CMakeLists.txt, the one place the layer picture is written."""
    depends = {}
    for module in sorted(os.listdir(src)):
        cmake = os.path.join(src, module, 'CMakeLists.txt')
        if not os.path.isfile(cmake):
            continue
        with open(cmake, encoding='utf-8') as f:
            m = MODULE.search(f.read())
        if not m or m.group(1) != module:
            raise SystemExit(f'{cmake}: no vt_module({module} ...)')
        words = m.group(2).split()
        deps = []
        if 'DEPENDS' in words:
            for w in words[words.index('DEPENDS') + 1:]:
                if w.isupper():
                    break
                deps.append(w)
        depends[module] = deps
    closure = {}

    def reach(module, path=()):
        if module in path:
            raise SystemExit(f'the modules depend on each other in a circle: {" -> ".join(path + (module,))}')
        if module not in closure:
            below = set()
            for d in depends.get(module, []):
                below |= {d} | reach(d, path + (module,))
            closure[module] = below
        return closure[module]

    for module in depends:
        reach(module)
    return closure


INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def problems(src):
    allowed = allowed_modules(src)
    for root, _, files in sorted(os.walk(src)):
        for name in sorted(files):
            if not name.endswith(('.hpp', '.cpp')):
                continue
            path = os.path.join(root, name)
            module = os.path.relpath(path, src).split(os.sep)[0]
            if module not in allowed:
                yield f'{path}:1: a file outside the modules ({", ".join(allowed)})'
                continue
            with open(path, encoding='utf-8') as f:
                for number, line in enumerate(f, 1):
                    m = INCLUDE.match(line)
                    if not m or m.group(1).startswith('vibrotriax/'):  # generated headers
                        continue
                    target = m.group(1).split('/')
                    if target[0] not in allowed:
                        yield f'{path}:{number}: "{m.group(1)}" names no module'
                    elif target[0] != module and target[0] not in allowed[module]:
                        yield (f'{path}:{number}: "{m.group(1)}" points up a layer: {module} may '
                               f'include {", ".join(sorted(allowed[module])) or "no other module"}')
                    elif target[0] != module and 'detail' in target[1:-1]:
                        yield f'{path}:{number}: "{m.group(1)}" is private to {target[0]}'


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), '..', 'src')
    found = list(problems(os.path.normpath(src)))
    for line in found:
        print(line)
    return 1 if found else 0


if __name__ == '__main__':
    sys.exit(main())
