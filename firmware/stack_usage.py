#!/usr/bin/env python3
"""Worst-case stack of the firmware images, from the compiler's own numbers.

Inputs: the -fcallgraph-info=su graphs (.ci, VCG text: one node per function with its frame size from
-fstack-usage, one edge per call site) of the firmware and startup translation units, and the linked ELF. Frames of
functions that gcc did not compile here (newlib's libm, libgcc's soft-float double routines, memcpy) are read from
their prologues in `arm-none-eabi-objdump -d` (push / stmdb / vpush register lists, sub sp, #imm), and their calls
from bl / b.w instructions, so the bound covers the whole image. The worst chain is the longest path from
Reset_Handler in that call graph; self-recursion is bounded by --recursion NAME=DEPTH (frames on the stack at once),
any other cycle or an indirect call (blx reg) is reported as unbounded.

Usage: stack_usage.py ELF CI... [--recursion real_roots_in=10]
"""
import re
import subprocess
import sys
from collections import defaultdict


def parse_ci(paths):
    frames, labels, edges, qualifiers = {}, {}, defaultdict(set), {}
    node_re = re.compile(r'node: \{ title: "([^"]+)" label: "((?:[^"\\]|\\.)*)"')
    edge_re = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    for path in paths:
        with open(path) as f:
            for line in f:
                m = node_re.search(line)
                if m:
                    title, label = m.groups()
                    name = label.split("\\n")[0]
                    labels[title] = name
                    b = re.search(r"\\n(\d+) bytes \(([a-z,]+)\)", label)
                    if b:
                        frames[title] = int(b.group(1))
                        qualifiers[title] = b.group(2)
                    continue
                m = edge_re.search(line)
                if m:
                    edges[m.group(1)].add(m.group(2))
    return frames, labels, edges, qualifiers


def parse_objdump(elf):
    out = subprocess.run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", elf], check=True,
                         capture_output=True, text=True).stdout
    nm = subprocess.run(["arm-none-eabi-nm", elf], check=True, capture_output=True, text=True).stdout
    names_at = defaultdict(set)
    for line in nm.splitlines():
        p = line.split()
        if len(p) == 3 and p[1] in "TtWw":
            names_at[int(p[0], 16) & ~1].add(p[2])
    frames, calls, indirect = {}, defaultdict(set), set()
    cur, n_insn = None, 0
    for line in out.splitlines():
        m = re.match(r"^([0-9a-f]+) <([^>]+)>:", line)
        if m:
            cur, n_insn = m.group(2), 0
            frames[cur] = 0
            continue
        if cur is None or not re.match(r"^\s+[0-9a-f]+:", line):
            continue
        n_insn += 1
        ins = line.split(":", 1)[1].strip()
        if n_insn <= 12:  # prologue
            m = re.match(r"(push|stmdb\s+sp!,)\s*\{([^}]*)\}", ins)
            if m:
                frames[cur] += 4 * len(m.group(2).split(","))
            m = re.match(r"(vpush|vstmdb\s+sp!,)\s*\{([^}]*)\}", ins)
            if m:
                regs = m.group(2).split(",")
                size = 0
                for r in regs:
                    r = r.strip()
                    if "-" in r:
                        a, b = r.split("-")
                        cnt = int(b[1:]) - int(a[1:]) + 1
                    else:
                        a, cnt = r, 1
                    size += cnt * (8 if a.startswith("d") else 4)
                frames[cur] += size
            m = re.match(r"sub(\.w)?\s+sp,\s*(sp,\s*)?#(\d+)", ins)
            if m:
                frames[cur] += int(m.group(3))
        m = re.match(r"(bl|b\.w|b)\s+[0-9a-f]+ <([^>+]+)>", ins)
        if m and (m.group(1) == "bl" or m.group(2) != cur):
            calls[cur].add(m.group(2))
        if re.match(r"blx\s+r\d+", ins):
            indirect.add(cur)
    aliases = {}
    for names in names_at.values():
        for n in names:
            aliases[n] = names
    return frames, calls, indirect, aliases


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rec = {}
    for a in sys.argv[1:]:
        if a.startswith("--recursion"):
            pass
    it = iter(sys.argv[1:])
    for a in it:
        if a == "--recursion":
            k, v = next(it).split("=")
            rec[k] = int(v)
    args = [a for a in args if "=" not in a]
    elf, cis = args[0], args[1:]
    frames, labels, edges, quals = parse_ci(cis)
    ofr, ocalls, indirect, aliases = parse_objdump(elf)
    linked = set(ofr)

    # One graph: .ci titles for compiled code; objdump names for the rest. A .ci title is "file:mangled" or a plain
    # (extern "C" / library) name.
    def sym_of(title):
        return title.split(":")[-1]

    def node_frame(n):
        if n in frames:
            return frames[n]
        for a in aliases.get(n, {n}):
            if a in ofr:
                return ofr[a]
        return None

    def callees(n):
        if n in frames:
            return edges.get(n, set())
        out = set()
        for a in aliases.get(n, {n}):
            out |= ocalls.get(a, set())
        return out

    def pretty(n):
        return labels.get(n, n)

    def recursion_depth(n):
        for k, v in rec.items():
            if k in pretty(n):
                return v
        return None

    best = {}
    problems = []
    onstack = set()

    def cost(n):
        if n in best:
            return best[n]
        onstack.add(n)
        f = node_frame(n)
        if f is None:
            if sym_of(n) in linked or n in linked:
                f = ofr.get(sym_of(n), 0)
            else:
                problems.append(f"no frame size known for {pretty(n)} (not linked: inlined or removed?), counted as 0")
                f = 0
        mult = 1
        kids = callees(n)
        if n in kids:
            d = recursion_depth(n)
            if d is None:
                problems.append(f"UNBOUNDED: {pretty(n)} is recursive and no --recursion bound was given")
            else:
                mult = d
        if any(a in indirect for a in aliases.get(n, {n})):
            problems.append(f"UNBOUNDED: {pretty(n)} makes an indirect call (blx)")
        worst, path = 0, []
        for k in kids:
            if k == n:
                continue
            if k in onstack:
                problems.append(f"UNBOUNDED: call cycle through {pretty(n)} -> {pretty(k)}")
                continue
            c, p = cost(k)
            if c > worst:
                worst, path = c, p
        onstack.discard(n)
        best[n] = (f * mult + worst, [(n, f, mult)] + path)
        return best[n]

    root = "Reset_Handler"
    total, path = cost(root)
    all_frames = [(f, pretty(t)) for t, f in frames.items()]
    f_max, f_name = max(all_frames)
    lib_max = max(((ofr[n], n) for n in ofr if n not in {sym_of(t) for t in frames}), default=(0, ""))
    print(f"{elf}")
    print(f"  largest frame compiled here (-fstack-usage): {f_max} bytes, {f_name}")
    print(f"  largest frame in the linked libraries (objdump prologue): {lib_max[0]} bytes, {lib_max[1]}")
    print(f"  worst call chain from {root}: {total} bytes")
    for n, f, mult in path:
        src = "su" if n in frames else "objdump"
        rec_s = f" x {mult} (recursion bound)" if mult > 1 else ""
        print(f"    {f:5d} B{rec_s:24s} [{src}] {pretty(n)[:110]}")
    for p in sorted(set(problems)):
        print(f"  note: {p}")
    if any(p.startswith("UNBOUNDED") for p in problems):
        sys.exit(1)


if __name__ == "__main__":
    main()
