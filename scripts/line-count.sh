#!/usr/bin/env bash
# Lines of non-test code in crates/*/src, per file and in total.
#
# Usage: scripts/line-count.sh [TREE] [--files] [--exclude REGEX]
#   TREE       a checkout (default: the repository this script is in)
#   --files    print every file's count, not only the totals per crate
#   --exclude  leave out files whose path (relative to TREE) matches the Python regex
#
# What counts, precisely:
# - files: every `*.rs` and `*.wgsl` under `crates/*/src/`, except files named `*_test.rs` or
#   `tests.rs` (test modules kept in their own file: `#[cfg(test)] mod tests;` beside a
#   `foo/mod.rs`). Nothing under `tests/`, `examples/`, `benches/`, `fuzz/` or `scripts/` counts.
# - in a file: a line counts when, after removing comments, it holds anything but white space.
#   Comments are `//…` (so `///` and `//!` doc comments too) and `/* … */` (nested as in Rust).
#   A line with code and a trailing comment counts once.
# - test code is left out: an item preceded by `#[cfg(test)]` (a `mod tests { … }`, a test-only
#   `const`, `fn` or `impl`, with the attributes between) does not count, up to its closing `}`
#   or `;`, found by counting braces outside string and character literals and comments.
# - the attribute lines themselves (`#[derive(…)]`, `#[cfg(test)]`) count like any other code
#   line, except those of a test-only item.
set -euo pipefail
tree="$(cd "$(dirname "$0")/.." && pwd)"
files=0
exclude=""
while [ $# -gt 0 ]; do
  case "$1" in
    --files) files=1 ;;
    --exclude) exclude="$2"; shift ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) tree="$1" ;;
  esac
  shift
done
exec python3 - "$tree" "$files" "$exclude" <<'PY'
import os, re, sys
tree, show_files, exclude = sys.argv[1], sys.argv[2] == "1", sys.argv[3]
ex = re.compile(exclude) if exclude else None

def strip(text):
    """The text with comments and the contents of string/char literals blanked (newlines kept)."""
    out, i, n, depth = [], 0, len(text), 0
    while i < n:
        c = text[i]
        if text.startswith("/*", i):
            depth, i = 1, i + 2
            while i < n and depth:
                if text.startswith("/*", i): depth, i = depth + 1, i + 2
                elif text.startswith("*/", i): depth, i = depth - 1, i + 2
                else:
                    if text[i] == "\n": out.append("\n")
                    i += 1
            continue
        if text.startswith("//", i):
            while i < n and text[i] != "\n": i += 1
            continue
        m = re.match(r'b?r(#*)"', text[i:i+260]) if c in "rb" and (i == 0 or not (text[i-1].isalnum() or text[i-1] == "_")) else None
        if m:
            end = '"' + m.group(1)
            j = text.find(end, i + m.end())
            j = n if j < 0 else j + len(end)
            out.append('""' + "\n" * text.count("\n", i, j)); i = j
            continue
        if c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append('""' + "\n" * text.count("\n", i, j + 1)); i = j + 1
            continue
        if c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:i+12])
            if m:
                out.append("' '"); i += m.end(); continue
        out.append(c); i += 1
    return "".join(out)

def count(path):
    lines = strip(open(path, encoding="utf-8").read()).split("\n")
    total, i = 0, 0
    while i < len(lines):
        s = lines[i].strip()
        if s.startswith("#[cfg(test)]"):
            # skip this attribute, the attributes after it, and the item up to its end
            rest = s[len("#[cfg(test)]"):]
            j, depth, opened = i, 0, False
            buf = rest
            while True:
                for ch in buf:
                    if ch == "{": depth += 1; opened = True
                    elif ch == "}": depth -= 1
                t = buf.strip()
                if opened and depth == 0: break
                if not opened and t.endswith(";") and not t.startswith("#"): break
                j += 1
                if j >= len(lines): break
                buf = lines[j]
            i = j + 1
            continue
        if s: total += 1
        i += 1
    return total

per_crate, rows = {}, []
crates = os.path.join(tree, "crates")
for crate in sorted(os.listdir(crates)):
    src = os.path.join(crates, crate, "src")
    for root, _, names in os.walk(src):
        for name in sorted(names):
            if not (name.endswith(".rs") or name.endswith(".wgsl")) or name.endswith("_test.rs") or name == "tests.rs":
                continue
            p = os.path.join(root, name)
            rel = os.path.relpath(p, tree)
            if ex and ex.search(rel): continue
            c = count(p)
            rows.append((rel, c))
            per_crate[crate] = per_crate.get(crate, 0) + c
if show_files:
    for rel, c in sorted(rows):
        print(f"{c:7d}  {rel}")
for crate, c in per_crate.items():
    print(f"{c:7d}  {crate}")
print(f"{sum(per_crate.values()):7d}  total (non-test, non-blank, non-comment lines of crates/*/src/**/*.rs and *.wgsl)")
PY
