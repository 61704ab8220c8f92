#!/usr/bin/env python3
"""Fails when a function in the given directories is longer than the limit.

usage: function_length.py ROOT LIMIT DIR...

A function is a brace block whose opening line ends a signature: `) {`,
`) const {`, `) noexcept {`, a constructor's initialiser list ending in `) {`
(lambdas and control statements are part of the function that holds them).
Its length is counted from the line of `{` to the line of `}`. Comments and
string literals are blanked first, so braces in them do not count.
"""
import pathlib
import re
import sys

SIGNATURE = re.compile(r"\)\s*(const\s*)?(noexcept\s*)?(override\s*)?(->\s*[\w:<>,\s*&]+)?\{\s*$")
NOT_A_FUNCTION = re.compile(r"^\s*(\}\s*)?(if|for|while|switch|else|do|catch|try)\b|\[[&=\w, .]*\]\s*(\([^)]*\))?")


def blank(text: str) -> str:
    text = re.sub(r"/\*.*?\*/", lambda m: re.sub(r"[^\n]", " ", m.group(0)), text, flags=re.S)
    text = re.sub(r'R"(\w*)\((.*?)\)\1"', lambda m: re.sub(r"[^\n]", " ", m.group(0)), text, flags=re.S)
    text = re.sub(r'"(\\.|[^"\\\n])*"', '""', text)
    text = re.sub(r"'(\\.|[^'\\\n])*'", "''", text)
    return "\n".join(line.split("//")[0] for line in text.split("\n"))


def functions(path: pathlib.Path):
    lines = blank(path.read_text()).split("\n")
    stack = []
    for number, line in enumerate(lines, 1):
        for ch in line:
            if ch == "{":
                stack.append((number, line))
            elif ch == "}" and stack:
                start, opening = stack.pop()
                if SIGNATURE.search(opening) and not NOT_A_FUNCTION.search(opening):
                    # the outermost function only: skip blocks nested in a function
                    if not any(SIGNATURE.search(o) and not NOT_A_FUNCTION.search(o) for _, o in stack):
                        yield number - start + 1, start


def main() -> int:
    root, limit, dirs = pathlib.Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
    long = []
    for d in dirs:
        for path in sorted((root / d).rglob("*")):
            if path.suffix in (".cpp", ".hpp") and path.is_file():
                long += [(n, path.relative_to(root), s) for n, s in functions(path) if n > limit]
    for n, path, start in sorted(long, reverse=True):
        print(f"{path}:{start}: function of {n} lines (limit {limit})")
    if long:
        return 1
    print(f"every function in {', '.join(dirs)} has at most {limit} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main())
