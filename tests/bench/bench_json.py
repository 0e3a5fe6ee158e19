#!/usr/bin/env python3
"""JSON for the bench scripts, written with the json module (never by string pasting).

    bench_json.py object OUT KEY=VALUE ...   one object into OUT
    bench_json.py append LINES KEY=VALUE ... one object appended to LINES (one JSON per line)
    bench_json.py list LINES OUT [KEY]       LINES' objects as a list into OUT ({KEY: list} if KEY)

A VALUE is read as JSON where it parses (numbers, true, null, objects), else kept as a string;
VALUE @FILE embeds that JSON file. A file that does not parse stops the script, naming it.
"""
import json
import sys


def value_of(text):
    if text.startswith("@"):
        return load(text[1:])
    try:
        return json.loads(text)
    except ValueError:
        return text


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        sys.exit("bench_json: %s is not readable JSON: %s" % (path, e))


def pairs(items):
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep:
            sys.exit("bench_json: '%s' is not KEY=VALUE" % item)
        out[key] = value_of(text)
    return out


def dump(obj, path):
    with open(path, "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    command, path, rest = argv[1], argv[2], argv[3:]
    if command == "object":
        dump(pairs(rest), path)
    elif command == "append":
        with open(path, "a") as f:
            f.write(json.dumps(pairs(rest)) + "\n")
    elif command == "list":
        try:
            rows = [json.loads(line) for line in open(path) if line.strip()]
        except OSError:
            rows = []
        dump({rest[1]: rows} if len(rest) > 1 else rows, rest[0])
    else:
        sys.exit("bench_json: unknown command '%s'\n%s" % (command, __doc__))


if __name__ == "__main__":
    main(sys.argv)
