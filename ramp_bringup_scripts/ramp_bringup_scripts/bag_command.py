"""bag: maintenance of rosbag2 MCAP bag directories.

    ros2 run ramp_bringup_scripts bag reindex DIR   # a bag whose writer died, made readable
    ros2 run ramp_bringup_scripts bag info DIR      # topics, counts, completeness, damage
    ros2 run ramp_bringup_scripts bag tf DIR --out NEW  # a copy with /tf and /tf_static

Exit codes: 0 done, 2 no such bag (or it cannot be written), 3 done around damage (what
could not be read is listed on stderr).
"""
from __future__ import annotations

import argparse
import sys

import yaml

from .bag import METADATA, read_bag, reindex
from .tf_bag import add_transforms


def info(directory: str) -> tuple[str, list[str]]:
    contents, messages = read_bag(directory)
    count = sum(1 for _ in messages)
    meta = {}
    try:
        meta = yaml.safe_load((contents.directory / METADATA).read_text())[
            "rosbag2_bagfile_information"].get("custom_data") or {}
    except (OSError, KeyError, TypeError, yaml.YAMLError):
        pass
    finalised = ("no (reindexed from " + meta["reindexed_from"] + ")"
                 if "reindexed_from" in meta else
                 {"true": "yes", "false": "no"}.get(meta.get("complete"), "unknown"))
    lines = [f"bag {directory}: {count} messages readable; its recorder finalised it: "
             f"{finalised}"]
    lines += [f"  {t.name} [{t.type}]: {t.message_count}" for t in contents.topics.values()]
    return "\n".join(lines), contents.errors


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="ramp-bag", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="verb", required=True)
    verbs = {}
    for verb, text in (("reindex", "rewrite a bag whose writer died into a complete one"),
                       ("info", "what a bag holds, and its damage"),
                       ("tf", "write a copy of a bag with /tf and /tf_static added")):
        verbs[verb] = sub.add_parser(verb, help=text)
        verbs[verb].add_argument("bag", help="bag directory")
    verbs["tf"].add_argument("--out", required=True, help="the new bag's directory")
    argv = sys.argv[1:] if args is None else args
    opts, _ = parser.parse_known_args(argv)  # ros2 run may append ROS arguments
    try:
        if opts.verb == "reindex":
            errors = reindex(opts.bag).errors
            print(f"ramp-bag: {opts.bag} reindexed")
        elif opts.verb == "tf":
            errors = add_transforms(opts.bag, opts.out).errors
            print(f"ramp-bag: {opts.out}: {opts.bag} with /tf and /tf_static")
        else:
            text, errors = info(opts.bag)
            print(text)
    except (FileNotFoundError, FileExistsError, OSError, ValueError) as exc:
        print(f"ramp-bag: {exc}", file=sys.stderr)
        return 2
    for err in errors:
        print(f"ramp-bag: warning: {err}", file=sys.stderr)
    return 3 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
