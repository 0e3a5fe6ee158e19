#!/usr/bin/env python3
"""The one reader of Pulmo parameter files (.prm) for scripts. Standard library only.

Format (deal.II / lifex syntax, read by every pulmo-* stage through pipeline/params.cpp):

    # a comment: '#' to the end of any line
    subsection time
      set time step = 1e-4   # a trailing comment
      subsection nested
        set key = value
      end
    end

A key is addressed by its path, the enclosing subsections and the key joined by '/':
'time/time step', 'time/nested/key', 'valve/half thickness'. The key is the text between
'set' and the first '=' (spaces inside it kept), the value the text after that '=',
trimmed and otherwise verbatim (it may hold '=', ';', ',' or ':'; it cannot hold '#').
Blank lines are skipped. Several files can be read in order: a later file overrides the
keys it sets (a case's fsi.demo.prm over data/defaults/fsi.demo.prm, pipeline/stages.mk).

Why one reader: scripts used to parse these files by hand, each differently, and some
ignored the subsections, so the first 'set half thickness' of any subsection won. This
module follows pipeline/params.cpp's parse_prm line for line (the same trimming, the same
comment rule, the same errors), so a script sees what the stages see.

Python:
    import pulmo_prm
    prm = pulmo_prm.read("data/defaults/fsi.demo.prm", "my-case/fsi.demo.prm")
    pulmo_prm.get(prm, "valve/coupling")                  # 'implicit'
    pulmo_prm.get_float(prm, "time/time step")            # 0.004
    pulmo_prm.get_float(["a.prm", "b.prm"], "valve/open fraction", 1.0)

Command line:
    python3 pipeline/pulmo_prm.py FILE [FILE...] --get 'time/time step' [--default V]
        prints the value; when no file sets the key, prints V if --default is given,
        else exits 1 with one sentence on stderr naming the key and the files
    python3 pipeline/pulmo_prm.py FILE [FILE...] --dump
        prints every 'path = value' line (sorted by path)

Errors raise ValueError with one line: FILE:LINE for an 'end' without its 'subsection',
a subsection never closed (the line of its 'subsection'), a 'set' without '=' or without a
key, a line that is neither 'subsection NAME', 'set key = value', 'end', a comment nor
blank; FILE for a missing or unreadable file. The command line prints that line, exit 1.
"""
import argparse
import sys

_SPACE = " \t\r\n"  # what params.cpp's trim() removes


def _trim(s):
    return s.strip(_SPACE)


def parse_text(text, source="<text>"):
    """The 'set' lines of one file's TEXT as a list of (path, value, 'SOURCE:LINE'), in order."""
    out = []
    sections = []  # (name, line number of its 'subsection')
    for number, raw in enumerate(text.split("\n"), 1):
        where = "%s:%d" % (source, number)
        line = _trim(raw.split("#", 1)[0])
        if not line:
            continue
        if line.startswith("subsection") and (len(line) == 10 or line[10] in _SPACE):
            name = _trim(line[10:])
            if not name:
                raise ValueError("%s: 'subsection' without a name" % where)
            sections.append((name, number))
        elif line == "end":
            if not sections:
                raise ValueError("%s: 'end' without a matching 'subsection'" % where)
            sections.pop()
        elif line.startswith("set") and len(line) > 3 and line[3] in _SPACE:
            eq = line.find("=")
            if eq < 0:
                raise ValueError("%s: expected 'set key = value', got '%s'" % (where, line))
            key = _trim(line[3:eq])
            if not key:
                raise ValueError("%s: 'set' without a key before '='" % where)
            path = "/".join([s for s, _ in sections] + [key])
            out.append((path, _trim(line[eq + 1:]), where))
        else:
            raise ValueError("%s: cannot read '%s' (expected 'subsection NAME', 'set key = value' or 'end')"
                             % (where, line))
    if sections:
        name, number = sections[-1]
        raise ValueError("%s:%d: subsection '%s' is never closed with 'end'" % (source, number, name))
    return out


def read_entries(*paths):
    """{path: (value, 'FILE:LINE')} over the files in order, a later file overriding."""
    entries = {}
    for name in paths:
        try:
            with open(name, encoding="utf-8", newline="") as f:
                text = f.read()
        except (OSError, UnicodeDecodeError) as e:
            why = getattr(e, "strerror", None) or str(e)
            raise ValueError("%s: cannot read the parameter file (%s)" % (name, why)) from None
        for path, value, where in parse_text(text, name):
            entries[path] = (value, where)
    return entries


def read(*paths):
    """{'subsection/.../key': value} of the .prm files PATHS, in order: a later file overrides."""
    return {k: v for k, (v, _) in read_entries(*paths).items()}


def _as_dict(paths_or_dict):
    if isinstance(paths_or_dict, dict):
        return paths_or_dict
    if isinstance(paths_or_dict, str):
        return read(paths_or_dict)
    return read(*paths_or_dict)


def get(paths_or_dict, key, default=None):
    """The value text of KEY ('subsection/.../key') in a dict from read() or in the file(s)
    PATHS_OR_DICT (one path or a list, later files overriding), else DEFAULT."""
    return _as_dict(paths_or_dict).get(key, default)


def get_float(paths_or_dict, key, default=None):
    """get() as a float; DEFAULT (returned as given) when absent; ValueError when the value
    is not a number."""
    value = get(paths_or_dict, key)
    if value is None:
        return default
    try:
        return float(value)
    except ValueError:
        raise ValueError("parameter '%s' = '%s' is not a number" % (key, value)) from None


def main(argv=None):
    ap = argparse.ArgumentParser(prog="pulmo_prm.py", description="Read Pulmo .prm parameter files "
                                 "(later files override earlier ones).")
    ap.add_argument("files", nargs="+", metavar="FILE")
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--get", metavar="KEY", help="print the value of KEY ('subsection/.../key')")
    what.add_argument("--dump", action="store_true", help="print every 'path = value' line")
    ap.add_argument("--default", metavar="VALUE", help="with --get: print VALUE when no file sets KEY")
    args = ap.parse_args(argv)
    try:
        prm = read(*args.files)
    except ValueError as e:
        print("pulmo_prm: %s" % e, file=sys.stderr)
        return 1
    if args.dump:
        for k in sorted(prm):
            print("%s = %s" % (k, prm[k]))
        return 0
    if args.get in prm:
        print(prm[args.get])
        return 0
    if args.default is not None:
        print(args.default)
        return 0
    print("pulmo_prm: no parameter file sets '%s' (read %s)." % (args.get, ", ".join(args.files)), file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
