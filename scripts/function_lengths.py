#!/usr/bin/env python3
"""Lists the longest function bodies of C++ files, in lines, and those over a
limit: `scripts/function_lengths.py [--limit 150] [DIR...]` (default:
compiler). Braces are matched with strings and comments blanked out; a brace
after `)` outside a function opens a function, and lambdas count with the
function they are in. Exits 1 when a function is over the limit."""
import argparse
import pathlib
import re
import sys


def blank_literals(src):
    """The source with strings, characters and comments blanked (newlines
    kept), so that their braces do not count."""
    out, i, n = [], 0, len(src)
    while i < n:
        if src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
        elif src.startswith("/*", i):
            j = src.find("*/", i) + 2
        elif src.startswith('R"(', i):
            j = src.find(')"', i) + 2
        elif src[i] in "\"'":
            j = i + 1
            while src[j] != src[i]:
                j += 2 if src[j] == "\\" else 1
            j += 1
        else:
            out.append(src[i])
            i += 1
            continue
        out.append(re.sub(r"[^\n]", " ", src[i:j]))
        i = j
    return "".join(out)


def functions(path):
    """(lines, first line, signature) of each function of a file."""
    s = blank_literals(path.read_text())
    stack, last, found = [], 0, []
    for i, c in enumerate(s):
        if c == "{":
            head = s[last:i].strip()
            kind = "block"
            if all(k[0] != "fn" for k in stack):
                if re.search(r"\b(namespace|struct|class|enum|union)\b[^()]*$",
                             head) or head.endswith("="):
                    kind = "scope"
                elif ")" in head and not re.match(
                        r"^(if|for|while|switch|else|do)\b",
                        head.split("\n")[-1].strip()):
                    kind = "fn"
                else:
                    kind = "scope"
            start = s.count("\n", 0, last + len(s[last:i]) -
                            len(s[last:i].lstrip())) + 1
            stack.append((kind, start, head.split("\n")[0][:70]))
            last = i + 1
        elif c == "}":
            kind, start, name = stack.pop()
            if kind == "fn":
                found.append((s.count("\n", 0, i) + 2 - start, start, name))
            last = i + 1
        elif c == ";":
            last = i + 1
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dirs", nargs="*", default=["compiler"])
    parser.add_argument("--limit", type=int, default=150)
    parser.add_argument("--most", type=int, default=10)
    args = parser.parse_args()
    rows = []
    for d in args.dirs:
        for path in sorted(pathlib.Path(d).rglob("*")):
            if path.suffix in (".cpp", ".hpp"):
                rows += [(n, str(path), line, name)
                         for n, line, name in functions(path)]
    rows.sort(reverse=True)
    for n, path, line, name in rows[:args.most]:
        print(f"{n:5} {path}:{line}  {name}")
    over = [r for r in rows if r[0] > args.limit]
    print(f"{len(over)} function(s) over {args.limit} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
