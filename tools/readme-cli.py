#!/usr/bin/env python3
"""The command-line reference (docs/cli.md, and the README's command list) is the program's own
--help, not written by hand.

usage: tools/readme-cli.py [--write] WHITTED

Each block of docs/cli.md and README.md that starts with a line
    <!-- whitted COMMAND --help: SECTION -->
and ends with the next `<!-- end -->` line holds, in a ```text fence, the section SECTION
(a CLI11 option group such as "Knobs (RenderSettings)", or a footer paragraph such as
"viewer keys") of `whitted COMMAND --help` (COMMAND may be a command and its subcommand,
`farm submit`); the block `<!-- whitted --help: commands -->`
holds every command's usage line and description. Without --write, exits 1 naming every block that
differs (tests/cli/readme_cli.sh runs it so); with --write, rewrites them.
"""
import pathlib
import re
import subprocess
import sys

FILES = ("docs/cli.md", "README.md")  # relative to the repository root
MARK = re.compile(r"^<!-- whitted (?:(?P<cmd>[\w-]+(?: [\w-]+)?) )?--help: (?P<section>.+?) -->$")


def run(whitted, *args):
    return subprocess.run([whitted, *args, "--help"], check=True, capture_output=True, text=True).stdout


def commands(whitted):
    """The block `<!-- whitted --help: commands -->`: each subcommand's usage line and
    description, the subcommands as `whitted --help` lists them (unindented names)."""
    text = run(whitted)
    names = re.findall(r"^([a-z][\w-]*)$", text.split("\nSubcommands:\n", 1)[1], re.M)
    rows = []
    for name in names:
        lines = run(whitted, name).split("\n")
        usage = lines[1].removeprefix("Usage: ").replace(" [OPTIONS]", "")
        rows.append((usage + " [options]", lines[0]))
    width = max(len(u) for u, _ in rows) + 2
    return "\n".join(u.ljust(width) + d for u, d in rows)


def sections(help_text):
    """CLI11's help: paragraphs separated by blank lines; a paragraph whose first line ends in
    ':' is the section of that title."""
    out = {}
    for para in help_text.split("\n\n"):
        lines = para.strip("\n").split("\n")
        if lines and lines[0].endswith(":"):
            out[lines[0][:-1]] = "\n".join(line.rstrip() for line in lines[1:])
    return out


def main():
    args = sys.argv[1:]
    write = "--write" in args
    args = [a for a in args if a != "--write"]
    if len(args) != 1:
        sys.exit(__doc__)
    whitted = args[0]
    root = pathlib.Path(__file__).resolve().parent.parent
    helps, stale, blocks = {}, [], 0
    for name in FILES:
        n, changed = update(root / name, whitted, helps, write)
        blocks += n
        stale += [f"{name}: {c}" for c in changed]
    if blocks == 0:
        sys.exit("readme-cli: " + " and ".join(FILES) + " have no generated blocks")
    if write:
        print(f"readme-cli: {blocks} block(s) written")
    elif stale:
        print("readme-cli: blocks differ from --help: " + "; ".join(stale) +
              " (tools/readme-cli.py --write WHITTED rewrites them)")
        sys.exit(1)
    else:
        print(f"readme-cli: {blocks} block(s) match --help")


def update(path, whitted, helps, write):
    """The generated blocks of one file: how many, and which differ from --help (rewritten
    with WRITE)."""
    lines = path.read_text().split("\n")
    out, stale, blocks = [], [], 0
    i = 0
    while i < len(lines):
        m = MARK.match(lines[i])
        out.append(lines[i])
        i += 1
        if not m:
            continue
        blocks += 1
        cmd, section = m.group("cmd") or "", m.group("section")
        if cmd not in helps:
            helps[cmd] = {"commands": commands(whitted)} if cmd == "" else sections(run(whitted, *cmd.split()))
        if section not in helps[cmd]:
            sys.exit(f"readme-cli: `whitted {cmd} --help` has no section '{section}'")
        end = i
        while end < len(lines) and lines[end] != "<!-- end -->":
            end += 1
        if end == len(lines):
            sys.exit(f"readme-cli: {path.name}: the block '{cmd}: {section}' has no <!-- end --> line")
        want = ["```text"] + helps[cmd][section].split("\n") + ["```"]
        if lines[i:end] != want:
            stale.append(f"{cmd} --help: {section}")
        out += want
        i = end
    if write and stale:
        path.write_text("\n".join(out))
    return blocks, stale


if __name__ == "__main__":
    main()
