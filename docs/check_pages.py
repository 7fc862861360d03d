"""Checks built HTML pages as a reader's browser shows them (make docs).

For each page given: headless Chromium (Debian's) loads it, prints the rendered DOM and takes a
screenshot (<out>/screens/<name>.png). The check fails when the page did not render, when the rendered
page lacks the text expected on it, when a local link or image of the page points to a file or an
anchor that does not exist, when the rendered page shows a cross-reference that did not resolve (Sphinx:
an xref outside a link; Doxygen: a @ref or \\ref left as text), or when a Python signature on it shows
an untyped `object` parameter.

Usage: python docs/check_pages.py OUT_DIR PAGE[=EXPECTED TEXT] ...   (PAGE relative to OUT_DIR)
"""
import html.parser
import os
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.parse

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars", "--window-size=1280,1400",
]


class _Links(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("id", "name"):
            if a.get(key):
                self.ids.add(a[key])
        for key in ("href", "src"):
            if a.get(key) and (tag != "link" or a.get("rel") in ("stylesheet", None)):
                self.links.append(a[key])


class _Rendered(html.parser.HTMLParser):
    """The rendered DOM: unresolved cross-references and the text of Python signatures."""

    def __init__(self):
        super().__init__()
        self.stack, self.unresolved, self.signatures, self._sig = [], [], [], None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        classes = (a.get("class") or "").split()
        if tag in ("span", "code") and "xref" in classes and not any(t == "a" for t, _ in self.stack):
            self.unresolved.append("")
        if tag == "dt" and "sig" in classes:
            self._sig = len(self.stack)
            self.signatures.append("")
        if tag not in ("br", "img", "meta", "link", "input", "hr", "wbr"):
            self.stack.append((tag, classes))

    def handle_endtag(self, tag):
        for i in range(len(self.stack) - 1, -1, -1):
            if self.stack[i][0] == tag:
                del self.stack[i:]
                break
        if self._sig is not None and len(self.stack) <= self._sig:
            self._sig = None

    def handle_data(self, data):
        if self.unresolved and self.unresolved[-1] == "" and any("xref" in c for _, c in self.stack[-2:]):
            self.unresolved[-1] = data.strip()
        if self._sig is not None:
            self.signatures[-1] += data


def _parse(path):
    p = _Links()
    with open(path, encoding="utf-8", errors="replace") as f:
        p.feed(f.read())
    return p


def chromium(args, profile):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        raise SystemExit("check_pages: chromium is not installed (Debian: apt-get install chromium)")
    cmd = [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def check(out, page, expected, profile):
    path = os.path.join(out, page)
    problems = []
    if not os.path.isfile(path):
        return [f"{page}: not built"]
    url = "file://" + os.path.abspath(path)
    dom = chromium(["--dump-dom", url], profile)
    if dom.returncode != 0 or "<body" not in dom.stdout:
        problems.append(f"{page}: Chromium did not render it (exit {dom.returncode}): {dom.stderr[-300:]}")
    else:
        if expected and expected not in html.unescape(dom.stdout):
            problems.append(f"{page}: the rendered page does not show '{expected}'")
        rendered = _Rendered()
        rendered.feed(dom.stdout)
        for ref in rendered.unresolved:
            problems.append(f"{page}: unresolved cross-reference '{ref}'")
        for sig in rendered.signatures:
            sig = " ".join(sig.split())
            if re.search(r":\s*object\b", sig):
                problems.append(f"{page}: untyped parameter (object) in the signature {sig[:160]}")
        if re.search(r"[@\\]ref\s+\w", html.unescape(dom.stdout)):
            problems.append(f"{page}: a Doxygen \\ref left as text")
    shot = os.path.join(out, "screens", page.replace("/", "_").replace(".html", ".png"))
    os.makedirs(os.path.dirname(shot), exist_ok=True)
    r = chromium(["--virtual-time-budget=3000", f"--screenshot={shot}", url], profile)
    if r.returncode != 0 or not os.path.isfile(shot):
        problems.append(f"{page}: no screenshot (exit {r.returncode})")
    # Local links and images: the file must exist, and so must the anchor.
    for link in _parse(path).links:
        u = urllib.parse.urlparse(link)
        if u.scheme or link.startswith("//") or link.startswith("javascript:"):
            continue
        target = os.path.normpath(os.path.join(os.path.dirname(path), urllib.parse.unquote(u.path))) if u.path else path
        if not os.path.exists(target):
            problems.append(f"{page}: broken link {link}")
        elif u.fragment and target.endswith(".html") and u.fragment not in _parse(target).ids:
            problems.append(f"{page}: link {link}: no anchor '{u.fragment}' in {os.path.relpath(target, out)}")
    return problems


def main(argv):
    if len(argv) < 3:
        raise SystemExit(__doc__)
    out = argv[1]
    problems = []
    with tempfile.TemporaryDirectory() as profile:
        for spec in argv[2:]:
            page, _, expected = spec.partition("=")
            found = check(out, page, expected, profile)
            print(f"  {page}: {'ok' if not found else f'{len(found)} problem(s)'}")
            problems += found
    for p in problems:
        print("  " + p)
    print(f"check_pages: {len(argv) - 2} pages, {len(problems)} problems; screenshots in {out}/screens/")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
