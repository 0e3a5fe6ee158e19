#!/usr/bin/env python3
"""Opens pulmo-post's report.html in headless Chromium the way a person does (tests/e2e/README.md).

usage: check_report.py REPORT.html OUT_DIR [--chromium PATH]

At a 1366x768 window it checks that every <img> loaded (complete, naturalWidth > 0) and that
the page has no horizontal scroll (document.documentElement.scrollWidth <= the visible width,
window.innerWidth less a vertical scrollbar, i.e. documentElement.clientWidth), and reports the title, images, tables, h1/h2 headings and elements beyond the viewport's right
edge. Writes OUT_DIR/browser-check.json (every measurement), OUT_DIR/report-1366x768.png (the
first screen) and OUT_DIR/report-full.png (the whole page, at most 16000 px high).

The browser: --chromium PATH, else $PULMO_CHROMIUM, else `chromium` on PATH.
Exit status: 0 all checks pass; 1 a check failed (one line per failure); 2 usage;
77 Chromium is not installed or cannot start (ctest reports the test as skipped).
Standard library only."""
import html
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile

WIDTH, HEIGHT = 1366, 768
FULL_HEIGHT_CAP = 16000
TIMEOUT_S = 60                  # wall-clock limit of each Chromium run
VIRTUAL_TIME_BUDGET_MS = 30000  # virtual time the page gets to load its images
RESULT_ID = "pulmo-browser-check"
INSTALL_HINT = ("install it with `make deps` (Debian package `chromium`), "
                "or point PULMO_CHROMIUM at a Chromium/Chrome binary")

# Runs in the page: on the window's load event (all images loaded or failed), measures and
# writes the JSON into <pre id="pulmo-browser-check">, created last so it takes no part in
# the layout it measures.
PAGE_SCRIPT = r"""
<script>
(function () {
  var RESULT_ID = "%(id)s", errors = [], done = false;
  window.addEventListener("error", function (e) {
    var t = e.target;
    if (t && t !== window && t.tagName) {
      errors.push("resource error: <" + t.tagName.toLowerCase() + "> " + (t.currentSrc || t.src || t.href || ""));
    } else {
      errors.push("script error: " + e.message + (e.filename ? " at " + e.filename + ":" + e.lineno : ""));
    }
  }, true);
  function text(el) {
    return (el.textContent || "").replace(/\s+/g, " ").trim().slice(0, 60);
  }
  function depth(el) { var d = 0; while (el.parentElement) { el = el.parentElement; d++; } return d; }
  function desc(el) {
    var c = el.getAttribute("class");
    return { tag: el.tagName.toLowerCase(), id: el.id || "", "class": c || "", text: text(el) };
  }
  function measure(loadFired) {
    if (done) return;
    done = true;
    var de = document.documentElement, body = document.body || de;
    // the visible width: innerWidth less a vertical scrollbar (classic scrollbars take 15 px)
    var vw = Math.min(window.innerWidth, de.clientWidth), sx = window.scrollX, sy = window.scrollY;
    var images = Array.prototype.map.call(document.images, function (im) {
      return { src: im.getAttribute("src"), url: im.currentSrc || im.src, alt: im.getAttribute("alt") || "",
               complete: im.complete, naturalWidth: im.naturalWidth, naturalHeight: im.naturalHeight,
               width: im.width, height: im.height };
    });
    var headings = Array.prototype.map.call(document.querySelectorAll("h1, h2"), function (h) {
      return { level: h.tagName.toLowerCase(), text: text(h) };
    });
    var all = Array.prototype.slice.call(body.querySelectorAll("*"));
    var r1 = function (x) { return Math.round(x * 10) / 10; };
    var boxes = all.map(function (el) {
      var r = el.getBoundingClientRect(), left = r.left + sx;
      var sw = el.scrollWidth || 0, ow = el.offsetWidth !== undefined ? el.offsetWidth : r.width;
      // where its content ends: the box, or the content overflowing it when overflow-x is visible
      var visible = getComputedStyle(el).overflowX === "visible";
      var reach = left + (visible ? Math.max(r.width, sw) : r.width);
      var o = desc(el);
      o.left = r1(left); o.right = r1(r.right + sx); o.content_right = r1(reach);
      o.scrollWidth = sw; o.offsetWidth = ow; o.overflow_x = getComputedStyle(el).overflowX; o.depth = depth(el);
      return { el: el, o: o, reach: reach, shown: r.width > 0 || sw > 0 };
    });
    var beyond = [];
    boxes.forEach(function (b) {
      if (!b.shown || b.reach <= vw + 0.5) return;
      var clip = null;  // an ancestor that scrolls or clips it and itself ends within the viewport
      for (var a = b.el.parentElement; a && a !== body && a !== de; a = a.parentElement) {
        if (getComputedStyle(a).overflowX !== "visible" && a.getBoundingClientRect().right + sx <= vw + 0.5) {
          clip = a; break;
        }
      }
      b.o.clipped_by = clip ? desc(clip) : null;
      beyond.push(b.o);
    });
    var widest = boxes.slice().sort(function (p, q) {
      return (q.reach - p.reach) || (q.o.depth - p.o.depth);
    }).slice(0, 12).map(function (b) { return b.o; });
    // innermost first: the element that actually sticks out, before the ancestors it widens
    beyond.sort(function (p, q) { return (q.depth - p.depth) || (q.content_right - p.content_right); });
    var result = {
      load_fired: loadFired, visible_width: vw, ready_state: document.readyState, url: location.href,
      title: document.title,
      viewport: { innerWidth: window.innerWidth, innerHeight: window.innerHeight,
                  clientWidth: de.clientWidth, clientHeight: de.clientHeight,
                  devicePixelRatio: window.devicePixelRatio },
      document: { scrollWidth: de.scrollWidth, scrollHeight: de.scrollHeight,
                  bodyScrollWidth: body.scrollWidth, bodyOffsetWidth: body.offsetWidth,
                  bodyScrollHeight: body.scrollHeight, scrollX: sx, scrollY: sy },
      images: images, tables: document.querySelectorAll("table").length, headings: headings,
      elements: all.length, beyond_viewport_count: beyond.length, beyond_viewport: beyond.slice(0, 200),
      widest: widest, errors: errors
    };
    var pre = document.createElement("pre");
    pre.id = RESULT_ID;
    pre.style.display = "none";
    pre.textContent = JSON.stringify(result);
    (document.body || de).appendChild(pre);
  }
  window.addEventListener("load", function () {
    var go = function () { setTimeout(function () { measure(true); }, 50); };
    if (document.fonts && document.fonts.ready) document.fonts.ready.then(go, go); else go();
  });
  // the load event never came (an image that never answers): measure what there is
  setTimeout(function () { measure(false); }, %(fallback)d);
})();
</script>
"""


class CannotStart(Exception):
    pass


class Hung(Exception):
    pass


def find_chromium(option):
    name = option or os.environ.get("PULMO_CHROMIUM") or "chromium"
    if os.sep in name:
        return name if os.path.isfile(name) and os.access(name, os.X_OK) else None
    return shutil.which(name)


def run_chromium(chromium, extra, url):
    """Runs one headless Chromium with a fresh profile; returns (rc, stdout, stderr).
    Raises Hung after TIMEOUT_S (the whole process group is killed)."""
    profile = tempfile.mkdtemp(prefix="pulmo-chromium-profile-")
    cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-extensions", "--disable-dev-shm-usage", "--no-default-browser-check",
           "--mute-audio", "--force-device-scale-factor=1", "--user-data-dir=" + profile] + extra + [url]
    try:
        try:
            proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, start_new_session=True)
        except OSError as e:
            raise CannotStart(f"{chromium}: {e.strerror}")
        try:
            out, err = proc.communicate(timeout=TIMEOUT_S)
        except BaseException as e:  # the timeout, or SIGTERM/Ctrl-C: end its whole process group
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.communicate()
            if not isinstance(e, subprocess.TimeoutExpired):
                raise
            raise Hung(f"Chromium did not finish within {TIMEOUT_S} s and was killed "
                       f"({' '.join(extra)} {url})")
        return proc.returncode, out.decode("utf-8", "replace"), err.decode("utf-8", "replace")
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def stderr_tail(err, n=5):
    lines = [l for l in err.splitlines() if l.strip() and "dbus" not in l.lower()]
    return " | ".join(lines[-n:])


def png_size(path):
    try:
        with open(path, "rb") as f:
            head = f.read(24)
    except OSError:
        return None
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n":
        return None
    return list(struct.unpack(">II", head[16:24]))


def file_url(path):
    from urllib.request import pathname2url
    return "file://" + pathname2url(os.path.abspath(path))


def dom_pass(chromium, report, out_dir):
    """The report with PAGE_SCRIPT, as a hidden copy beside it (relative image paths resolve),
    rendered with --dump-dom; returns the page script's measurements (None: no result).
    Where the report's folder is read-only the copy goes to OUT_DIR with a <base href>."""
    folder = os.path.dirname(os.path.abspath(report))
    with open(report, "rb") as f:
        page = f.read()
    script = (PAGE_SCRIPT % {"id": RESULT_ID, "fallback": VIRTUAL_TIME_BUDGET_MS - 2000}).encode()
    cut = page.lower().rfind(b"</body>")
    page = page[:cut] + script + page[cut:] if cut >= 0 else page + script
    try:
        fd, tmp = tempfile.mkstemp(prefix=".pulmo-browser-check-", suffix=".html", dir=folder)
    except OSError:
        head = re.search(rb"<head[^>]*>", page, re.I)
        if not head:
            raise
        base = b'<base href="' + html.escape(file_url(folder) + "/").encode() + b'">'
        page = page[:head.end()] + base + page[head.end():]
        fd, tmp = tempfile.mkstemp(prefix=".pulmo-browser-check-", suffix=".html", dir=out_dir)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(page)
        rc, out, err = run_chromium(chromium, [f"--window-size={WIDTH},{HEIGHT}",
                                               f"--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}",
                                               "--dump-dom"], file_url(tmp))
    finally:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
    m = re.search(r'<pre id="%s"[^>]*>(.*?)</pre>' % RESULT_ID, out, re.S)
    if m:
        return json.loads(html.unescape(m.group(1))), rc, err
    if "<html" not in out.lower():
        # nothing rendered: is it this page, or can Chromium not start at all?
        prc, pout, perr = run_chromium(chromium, ["--dump-dom"], "about:blank")
        if "<html" not in pout.lower():
            raise CannotStart(f"{chromium} exited with status {prc} and rendered nothing even for "
                              f"about:blank ({stderr_tail(perr) or 'no message'})")
    return None, rc, err


def screenshot(chromium, report, path, height, scrollbars):
    if os.path.exists(path):
        os.unlink(path)
    rc, _, err = run_chromium(chromium, [f"--window-size={WIDTH},{height}",
                                         f"--virtual-time-budget={VIRTUAL_TIME_BUDGET_MS}",
                                         f"--screenshot={path}"] + ([] if scrollbars else ["--hide-scrollbars"]),
                                file_url(report))
    return {"path": path, "window": [WIDTH, height], "rc": rc, "size": png_size(path),
            "stderr": stderr_tail(err) if png_size(path) is None else ""}


def describe(e):
    s = e["tag"] + (("#" + e["id"]) if e["id"] else "") + (("." + e["class"].replace(" ", ".")) if e["class"] else "")
    return (f'{s} "{e["text"]}" scrollWidth {e["scrollWidth"]} offsetWidth {e["offsetWidth"]} '
            f'right edge {e["right"]} content to {e["content_right"]} px')


def main(argv):
    args, chromium_opt = [], None
    it = iter(argv)
    for a in it:
        if a == "--chromium":
            chromium_opt = next(it, None)
        elif a.startswith("--chromium="):
            chromium_opt = a.split("=", 1)[1]
        elif a in ("-h", "--help"):
            print(__doc__)
            return 0
        else:
            args.append(a)
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    report, out_dir = args
    chromium = find_chromium(chromium_opt)
    wanted = chromium_opt or os.environ.get("PULMO_CHROMIUM") or "chromium"
    if chromium is None:
        print(f"report_browser: skipped: Chromium ('{wanted}') is not installed or not on PATH; {INSTALL_HINT}.")
        return 77
    if not os.path.isfile(report):
        print(f"FAIL: report {report} does not exist (did e2e.tiny run?)")
        return 1
    os.makedirs(out_dir, exist_ok=True)
    json_path = os.path.join(out_dir, "browser-check.json")
    if os.path.exists(json_path):
        os.unlink(json_path)
    record = {"report": os.path.abspath(report), "chromium": chromium, "window": [WIDTH, HEIGHT],
              "timeout_s": TIMEOUT_S, "virtual_time_budget_ms": VIRTUAL_TIME_BUDGET_MS}
    failures = []
    try:
        page, rc, err = dom_pass(chromium, report, out_dir)
        record["dom_pass"] = {"rc": rc, "stderr": stderr_tail(err)}
        record["page"] = page
        if page is None:
            failures.append(f"the page script wrote no result (Chromium status {rc}: {stderr_tail(err) or 'no message'})")
        else:
            if not page["load_fired"]:
                failures.append(f"the window load event did not fire within the virtual time budget "
                                f"({VIRTUAL_TIME_BUDGET_MS} ms): some resource never finished loading")
            for im in page["images"]:
                if not (im["complete"] and im["naturalWidth"] > 0):
                    failures.append(f"image {im['src']} did not load (complete={str(im['complete']).lower()}, "
                                    f"naturalWidth={im['naturalWidth']}; {im['url']})")
            sw, vw = page["document"]["scrollWidth"], page["visible_width"]
            iw = page["viewport"]["innerWidth"]
            record["horizontal_scroll"] = sw > vw
            if sw > vw:
                culprits = [e for e in page["beyond_viewport"] if e["clipped_by"] is None]
                deepest = culprits[0] if culprits else None
                failures.append(f"horizontal scroll at {WIDTH}x{HEIGHT}: document scrollWidth {sw} px > "
                                f"the visible width {vw} px (window.innerWidth {iw} px"
                                + (f" less a {iw - vw} px scrollbar" if iw > vw else "") + f"), by {sw - vw} px"
                                + (f"; innermost element past the right edge: {describe(deepest)}" if deepest else ""))
        full_h = HEIGHT
        if page is not None:
            full_h = max(HEIGHT, min(FULL_HEIGHT_CAP, int(page["document"]["scrollHeight"])))
        shots = [screenshot(chromium, report, os.path.join(out_dir, "report-1366x768.png"), HEIGHT, True),
                 screenshot(chromium, report, os.path.join(out_dir, "report-full.png"), full_h, False)]
        record["screenshots"] = shots
        if page is not None:
            record["screenshots_full_page_truncated"] = page["document"]["scrollHeight"] > FULL_HEIGHT_CAP
        for s in shots:
            if s["size"] is None:
                failures.append(f"screenshot {s['path']} was not written (Chromium status {s['rc']}: "
                                f"{s['stderr'] or 'no message'})")
    except CannotStart as e:
        print(f"report_browser: skipped: Chromium cannot start: {e}; {INSTALL_HINT}.")
        return 77
    except Hung as e:
        failures.append(str(e))
    record["failures"] = failures
    record["passed"] = not failures
    with open(json_path, "w") as f:
        json.dump(record, f, indent=2)
        f.write("\n")

    for msg in failures:
        print("FAIL: " + msg)
    page = record.get("page")
    if page and record.get("horizontal_scroll"):
        print(f"  widest elements (where their content ends), visible width {page['visible_width']} px:")
        past = [e for e in page["widest"] if e["content_right"] > page["visible_width"] + 0.5]
        for e in (past or page["widest"][:3])[:8]:
            print("    " + describe(e))
    if page:
        n_ok = sum(1 for im in page["images"] if im["complete"] and im["naturalWidth"] > 0)
        summary = (f"'{page['title']}': {n_ok}/{len(page['images'])} images loaded, {page['tables']} tables, "
                   f"{len(page['headings'])} h1/h2, page {page['document']['scrollWidth']}x"
                   f"{page['document']['scrollHeight']} px, visible width {page['visible_width']} px "
                   f"(window {WIDTH}x{HEIGHT}), {page['beyond_viewport_count']} elements past the right edge")
    else:
        summary = "no page measurements"
    if failures:
        print(f"report_browser: {len(failures)} check(s) failed: {summary}; details in {json_path}")
        return 1
    print(f"report_browser: OK: {summary}; screenshots and browser-check.json in {out_dir}")
    return 0


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # so the temporary copy is removed
    sys.exit(main(sys.argv[1:]))
