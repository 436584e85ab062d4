#!/usr/bin/env python3
"""Checks a `dnd report` folder in a real browser (chromium-headless-shell).

Usage: browser_check.py --report DIR [--browser chromium-headless-shell] [--screenshot PNG]
       browser_check.py --dnd DND --work DIR   (generates a small report with `dnd bench report`)

Checks, one line each, exit status 1 when any fails (77 when the browser is missing):
  - index.html and a drill-down page load with no console error (and the check itself flags a
    page with a script error, so that it can fail);
  - every img src and link href of every page that points inside the folder resolves;
  - clicking a column heading of the results table reorders its rows in the DOM (ascending,
    then descending by the column's values);
  - a screenshot of the first screen is not blank: more than 5 % of its pixels are not white.
"""
import argparse
import html.parser
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import urllib.parse
import zlib

FAILURES = []


def check(ok, what):
    print(("ok      " if ok else "FAILED  ") + what)
    if not ok:
        FAILURES.append(what)


def run_browser(browser, url, extra, timeout=60):
    """Runs the browser on url and returns (stdout, stderr)."""
    cmd = [browser, "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
           "--enable-logging=stderr", "--v=0", "--allow-file-access-from-files"] + extra + [url]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return done.stdout, done.stderr


def console_errors(stderr):
    """Lines of the browser's log that report a page's console error or uncaught exception."""
    lines = []
    for line in stderr.splitlines():
        if "CONSOLE" in line and ("Uncaught" in line or "Error" in line or ":ERROR:" in line):
            lines.append(line)
        elif "Uncaught" in line:
            lines.append(line)
    return lines


def dump_dom(browser, path):
    out, err = run_browser(browser, "file://" + os.path.abspath(path),
                           ["--dump-dom", "--virtual-time-budget=2000"])
    return out, console_errors(err)


class Links(html.parser.HTMLParser):
    """Collects img src and a/link href values."""

    def __init__(self):
        super().__init__()
        self.targets = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag in ("img", "script") and a.get("src"):
            self.targets.append(a["src"])
        if tag in ("a", "link") and a.get("href"):
            self.targets.append(a["href"])


def local_targets(page_path, text):
    parser = Links()
    parser.feed(text)
    for target in parser.targets:
        parsed = urllib.parse.urlparse(target)
        if parsed.scheme or target.startswith("#") or target.startswith("//"):
            if parsed.scheme in ("http", "https") or target.startswith("//"):
                yield target, None  # external: not allowed in an offline report
            continue
        yield target, os.path.normpath(
            os.path.join(os.path.dirname(page_path), urllib.parse.unquote(parsed.path)))


class FirstTable(html.parser.HTMLParser):
    """The rows of the first table.sortable: (method text, data-v of column `column`)."""

    def __init__(self, column):
        super().__init__()
        self.column = column
        self.state = 0  # 0 before, 1 inside the table body, 2 done
        self.rows = []
        self.cell = -1
        self.text = ""

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if self.state == 0 and tag == "table" and "sortable" in (a.get("class") or ""):
            self.state = 1
        elif self.state == 1 and tag == "tr":
            self.rows.append(["", None])
            self.cell = -1
        elif self.state == 1 and tag == "td":
            self.cell += 1
            self.text = ""
            if self.cell == self.column:
                self.rows[-1][1] = float(a["data-v"]) if "data-v" in a else None

    def handle_endtag(self, tag):
        if self.state == 1 and tag == "td" and self.cell == 0:
            self.rows[-1][0] = self.text
        if self.state == 1 and tag == "table":
            self.state = 2

    def handle_data(self, data):
        if self.state == 1 and self.cell == 0:
            self.text += data


def table_rows(text, column):
    parser = FirstTable(column)
    parser.feed(text)
    return [r for r in parser.rows if r[1] is not None or r[0]]


def with_clicks(index_path, clicks):
    """Writes a copy of index.html that clicks the 2nd heading `clicks` times after load."""
    with open(index_path, encoding="utf-8") as f:
        text = f.read()
    script = ("<script>var h=document.querySelector('table.sortable th:nth-child(2)');"
              + "h.click();" * clicks + "</script>")
    copy = os.path.join(os.path.dirname(index_path), "_browser_check_%d.html" % clicks)
    with open(copy, "w", encoding="utf-8") as f:
        f.write(text.replace("</body>", script + "</body>"))
    return copy


def read_png_rgb(path):
    """Decodes an 8-bit RGB or RGBA, non-interlaced PNG: (width, height, rows of bytes, channels)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(path + ": not a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length = struct.unpack(">I", data[pos:pos + 4])[0]
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = header
    if depth != 8 or colour not in (2, 6) or interlace:
        raise ValueError(path + ": only 8-bit RGB/RGBA non-interlaced PNGs are read")
    channels = 3 if colour == 2 else 4
    raw, stride = zlib.decompress(idat), width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - channels] if x >= channels else 0
            b, c = previous[x], previous[x - channels] if x >= channels else 0
            if kind == 1:
                line[x] = (line[x] + a) & 255
            elif kind == 2:
                line[x] = (line[x] + b) & 255
            elif kind == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        previous = line
    return width, height, rows, channels


def non_background_share(png):
    """Share of pixels that are not white (the page background)."""
    width, height, rows, channels = read_png_rgb(png)
    white = 0
    pixel = b"\xff" * 3
    for line in rows:
        for x in range(0, width * channels, channels):
            if line[x:x + 3] == pixel:
                white += 1
    return 1.0 - white / float(width * height)


def check_report(browser, report, screenshot):
    index = os.path.join(report, "index.html")
    check(os.path.exists(index), "index.html exists")
    if FAILURES:
        return
    # Drill-down pages: frames/ of the report, or of its per-dataset reports (an experiment's).
    subreports = sorted(d for d in os.listdir(report)
                        if os.path.exists(os.path.join(report, d, "index.html")))
    frames = []
    for folder in [""] + subreports:
        dir_ = os.path.join(report, folder, "frames")
        if os.path.isdir(dir_):
            frames += sorted(os.path.join(folder, "frames", p) for p in os.listdir(dir_)
                             if p.endswith(".html"))
    check(len(frames) > 0, "the report has drill-down pages (%d)" % len(frames))

    # The check must be able to fail: a page with a script error is flagged.
    with tempfile.TemporaryDirectory() as tmp:
        bad = os.path.join(tmp, "bad.html")
        with open(bad, "w") as f:
            f.write("<!DOCTYPE html><html><body><script>undefinedFunction();</script></body></html>")
        _, errors = dump_dom(browser, bad)
        check(len(errors) > 0, "a page with a script error is reported as one")

    index_dom, errors = dump_dom(browser, index)
    check(not errors, "index.html loads with no console error" + "".join("\n  " + e for e in errors))
    check("<table class=\"sortable\">" in index_dom, "index.html's DOM has the sortable table")
    if frames:
        page = os.path.join(report, frames[len(frames) // 2])
        page_dom, errors = dump_dom(browser, page)
        check(not errors and "<table" in page_dom,
              "drill-down page %s loads with no console error" % frames[len(frames) // 2])

    # Every local img / link of every page resolves; nothing points outside the machine.
    pages = [index] + [os.path.join(report, d, "index.html") for d in subreports] + \
        [os.path.join(report, p) for p in frames]
    if os.path.exists(os.path.join(report, "audit.html")):
        pages.append(os.path.join(report, "audit.html"))
    missing, external, count = [], [], 0
    for page in pages:
        with open(page, encoding="utf-8") as f:
            text = f.read()
        for target, path in local_targets(page, text):
            count += 1
            if path is None:
                external.append(target)
            elif not os.path.exists(path):
                missing.append("%s -> %s" % (os.path.relpath(page, report), target))
    check(not missing, "all %d img/link targets of %d pages resolve%s" %
          (count, len(pages), "".join("\n  missing: " + m for m in missing[:10])))
    check(not external, "no external img/link/script%s" % "".join("\n  " + e for e in external[:5]))

    # Sorting: one click sorts the rows by the column ascending, a second one descending.
    before = table_rows(index_dom, 1)
    orders = []
    for clicks in (1, 2):
        copy = with_clicks(index, clicks)
        try:
            dom, errors = dump_dom(browser, copy)
        finally:
            os.remove(copy)
        check(not errors, "clicking a heading (%d click(s)) raises no error" % clicks)
        orders.append(table_rows(dom, 1))
    # Rows without a value (a method with no result) sort last either way; the others in order.
    values = [[v for _, v in rows if v is not None] for rows in orders]
    check(len(before) >= 2 and values[0] == sorted(values[0]) and
          values[1] == sorted(values[1], reverse=True) and
          [m for m, _ in orders[0]] != [m for m, _ in orders[1]],
          "sorting reorders the rows: %s -> %s -> %s" %
          ([m for m, _ in before], [m for m, _ in orders[0]], [m for m, _ in orders[1]]))

    # The first screen is not blank.
    shot = screenshot or os.path.join(report, "first_screen.png")
    if os.path.exists(shot):
        os.remove(shot)
    run_browser(browser, "file://" + os.path.abspath(index),
                ["--screenshot=" + os.path.abspath(shot), "--window-size=1280,900"])
    share = non_background_share(shot) if os.path.exists(shot) else 0.0
    check(share > 0.05, "screenshot %s: %.1f %% of pixels are not background (> 5 %%)" %
          (shot, 100 * share))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--report", help="report folder to check")
    parser.add_argument("--dnd", help="dnd binary, to generate a report first")
    parser.add_argument("--work", help="scratch folder for the generated report")
    parser.add_argument("--browser", default="chromium-headless-shell")
    parser.add_argument("--screenshot", help="where to write the screenshot")
    args = parser.parse_args()
    browser = shutil.which(args.browser)
    if browser is None:
        print("skipped: %s is not installed (scripts/install-deps.sh installs it)" % args.browser)
        return 77
    report = args.report
    if report is None:
        if not args.dnd or not args.work:
            parser.error("give --report DIR, or --dnd and --work to generate one")
        subprocess.run([args.dnd, "bench", "report", "--work", args.work, "--frames", "6",
                        "--methods", "3", "--width", "160", "--height", "120", "--points", "60"],
                       check=True, stdout=subprocess.DEVNULL)
        report = os.path.join(args.work, "report")
    check_report(browser, report, args.screenshot)
    print("%d check(s) failed" % len(FAILURES) if FAILURES else "all browser checks passed")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
