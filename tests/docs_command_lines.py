#!/usr/bin/python3
"""Every `graspflow ...` command line shown in README.md and docs/*.md parses: its subcommands
exist and every option it uses is one that subcommand lists in its --help.

Usage:
  docs_command_lines.py --graspflow BIN [--root DIR] [FILE.md ...]
      checks FILE.md (default: DIR/README.md and DIR/docs/*.md; DIR defaults to this script's
      repository); prints one line per problem, `FILE:LINE: problem (in: command)`, exit 1 if any
  docs_command_lines.py --graspflow BIN --self-test
      feeds the checker a fake document with known good and bad lines and checks that it reports
      exactly the bad ones, with their file, line and the unknown option or subcommand

Where command lines are found: lines of fenced code blocks that start with `graspflow ` or
`build/tools/graspflow/graspflow ` (backslash continuations joined, `# comments` dropped), and
inline code spans that start so (a span may wrap across lines of a paragraph or sit in a table).
Synopsis notation is read as the README writes it: `[...]` optional, `(A | B)` alternatives,
`stability|vae` alternative subcommands (each is checked), `\\|` an escaped pipe in a table,
`...` more of the same. Words that are not options (DIR, NAME, FILE, values) are not checked.

How options are known: `BIN <subcommands> --help` (CLI11's help: options are the lines under the
help that start with two spaces and a dash, subcommands the lines under "Subcommands:"). A word
that is not listed as a subcommand still counts as one when its --help describes another command
than its parent's (an alias such as the deprecated `benchmark`, the old name of `perf`).
Python 3 standard library only (run with /usr/bin/python3).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

PREFIXES = ("graspflow ", "build/tools/graspflow/graspflow ", "./build/tools/graspflow/graspflow ")
FENCE = re.compile(r"^\s*(```|~~~)")
# A code span: backticks around text that may wrap across lines but not across a blank line.
SPAN = re.compile(r"`((?:[^`\n]|\n(?![ \t]*\n))+)`")
OPTION = re.compile(r"^(--[A-Za-z][A-Za-z0-9_-]*|-[A-Za-z])")
PLACEHOLDER = re.compile(r"^(<[^>]+>|[A-Z][A-Z0-9_.]*)$")  # DIR, NAME, OUT.h5, <command>
ENV_ASSIGNMENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*=\S*\s+")


def strip_command(text):
    """The command after the binary's name, or None when text is not a graspflow command line."""
    text = text.strip()
    if text.startswith("$ "):
        text = text[2:].lstrip()
    while ENV_ASSIGNMENT.match(text):  # LP_NUM_THREADS=1 graspflow ...
        text = ENV_ASSIGNMENT.sub("", text, count=1)
    for prefix in PREFIXES:
        if text.startswith(prefix):
            return text[len(prefix):]
    if text in (p.strip() for p in PREFIXES):
        return ""
    return None


def extract(path):
    """(line number, command text after the binary) for every command line of a Markdown file."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    found = []
    prose = []  # the file with fenced blocks blanked, for the inline spans
    in_fence = False
    pending = None  # (first line, text) of a fenced command continued with a backslash
    for number, line in enumerate(lines, start=1):
        if FENCE.match(line):
            in_fence = not in_fence
            prose.append("")
            continue
        if not in_fence:
            prose.append(line)
            continue
        prose.append("")
        if pending is not None:
            text = pending[1] + " " + line.strip()
            start = pending[0]
        else:
            text, start = line, number
        # A shell comment: '#' at the start of a word.
        text = re.sub(r"(^|\s)#.*$", "", text)
        if text.rstrip().endswith("\\"):
            pending = (start, text.rstrip()[:-1])
            continue
        pending = None
        # Shell sequencing and pipes end the graspflow command (a pipe inside [...] or (...) is
        # synopsis, an alternative).
        for piece in split_shell(text):
            command = strip_command(piece)
            if command is not None:
                found.append((start, command))
    text = "\n".join(prose)
    for match in SPAN.finditer(text):
        body = match.group(1).replace("\n", " ")
        command = strip_command(body)
        if command is not None:
            found.append((text.count("\n", 0, match.start()) + 1, command))
    found.sort(key=lambda item: item[0])
    return found


def split_shell(text):
    pieces, depth, current, i = [], 0, "", 0
    while i < len(text):
        c = text[i]
        if c in "[(":
            depth += 1
        elif c in "])":
            depth = max(0, depth - 1)
        if depth == 0 and (text.startswith("&&", i) or text.startswith("||", i)):
            pieces.append(current)
            current, i = "", i + 2
            continue
        if depth == 0 and (c == ";" or (c == "|" and text[i - 1:i] == " ")):
            pieces.append(current)
            current, i = "", i + 1
            continue
        current += c
        i += 1
    pieces.append(current)
    return pieces


def tokens(command):
    """Words of a command line with synopsis brackets, parentheses and escapes removed."""
    command = command.replace("\\|", "|")
    command = re.sub(r"[\[\]()]", " ", command)
    words = []
    for word in command.split():
        word = word.strip("'\",;:")
        if not word or word == "|":
            continue
        # --shard-index/--shard-count: two options.
        if word.startswith("-") and "/-" in word:
            words.extend(w for w in word.split("/") if w)
        else:
            words.append(word)
    return words


class Help:
    """The subcommands and options of each subcommand chain, from the binary's --help."""

    def __init__(self, binary):
        self.binary = binary
        self.cache = {}

    def get(self, chain):
        chain = tuple(chain)
        if chain not in self.cache:
            try:
                run = subprocess.run([self.binary, *chain, "--help"], capture_output=True,
                                     text=True, timeout=120)
            except OSError as e:
                raise SystemExit(f"docs_command_lines: cannot run {self.binary}: {e}")
            if run.returncode != 0:
                raise SystemExit(f"docs_command_lines: '{self.binary} {' '.join(chain)} --help' "
                                 f"exited {run.returncode}: {run.stderr.strip()[:500]}")
            self.cache[chain] = parse_help(run.stdout)
        return self.cache[chain]

    def is_subcommand(self, chain, word):
        parent = self.get(chain)
        if word in parent["subcommands"]:
            return True
        if not re.fullmatch(r"[a-z][a-z0-9-]*", word):
            return False
        # An alias the parser does not list: its help describes another command than the parent.
        return self.get(chain + (word,))["usage"] != parent["usage"]


def parse_help(text):
    options, subcommands, usage, section = set(), set(), "", None
    for line in text.split("\n"):
        if line.startswith("Usage:"):
            usage = line
        if re.match(r"^\S.*:\s*$", line):
            section = line.strip()[:-1]
            continue
        if section == "Subcommands":
            m = re.match(r"^  ([A-Za-z][A-Za-z0-9_-]*)(\s|$)", line)
            if m:
                subcommands.add(m.group(1))
            continue
        m = re.match(r"^  (-\S+)", line)
        if m:
            for name in m.group(1).split(","):
                name = re.sub(r"[{=].*$", "", name)  # --flag{false}, --opt=default
                if name.startswith("-"):
                    options.add(name)
    options.update({"-h", "--help"})
    return {"options": options, "subcommands": subcommands, "usage": usage}


def check_command(help_, command):
    """Problems of one command line (a list of messages; empty when it parses)."""
    words = tokens(command)
    chains = [()]  # alternatives such as `train stability|vae` give several chains
    i = 0
    while i < len(words):
        word = words[i]
        if word.startswith("-"):
            break
        levels = [c for c in chains if help_.get(c)["subcommands"]]
        if not levels:
            break  # positionals and values from here on
        if word == "..." or PLACEHOLDER.match(word):
            return []  # `graspflow benchmark ...`, `graspflow perf KIND`: nothing more to check
        next_chains, problems = [], []
        for chain in chains:
            for alternative in word.split("|"):
                if help_.is_subcommand(chain, alternative):
                    next_chains.append(chain + (alternative,))
                else:
                    where = "graspflow" + "".join(" " + c for c in chain)
                    problems.append(f"unknown subcommand '{alternative}' of '{where}'")
        if problems:
            return problems
        chains = next_chains
        i += 1
    problems = []
    for word in words[i:]:
        m = OPTION.match(word)
        if not m or word in ("-", "--") or re.match(r"^-\d", word):
            continue
        name = m.group(1)
        for chain in chains:
            if name not in help_.get(chain)["options"]:
                where = "graspflow" + "".join(" " + c for c in chain)
                problem = f"unknown option '{name}' for '{where}'"
                if problem not in problems:
                    problems.append(problem)
    return problems


def check_files(help_, paths, root):
    problems, count = [], 0
    for path in paths:
        shown = os.path.relpath(path, root) if root else path
        for line, command in extract(path):
            count += 1
            for problem in check_command(help_, command):
                problems.append(f"{shown}:{line}: {problem} (in: graspflow {command.strip()})")
    return problems, count


SELF_TEST_DOC = """# A fake page
```sh
graspflow label --objects DIR -n 5 --shards OUT   # a good line
graspflow label --objects DIR --no-such-option 3
build/tools/graspflow/graspflow slurm label --objects O --shards S --tasks 4 \\
    --cpus-per-task 8 -Z
LP_NUM_THREADS=1 graspflow perf render --objects O --object N -j 1 && graspflow verify --bogus
```
Prose with `graspflow nosuchcommand --out X` and a good `graspflow config NAME`, a span that
wraps: `graspflow train stability\\|vae --objects DIR
--epochs E --no-such-epochs 3`, alternatives `graspflow perf label|nosuch`, and a table:

| command | what |
| --- | --- |
| `graspflow render (--objects DIR --object NAME \\| --mesh FILE) [--grid --no-grid] --out P` | x |
| `graspflow objects --out DIR [--seed S] [--force]` | a good row |

Not commands: `graspflow_objects`, `graspflow.shard`, `tools/graspflow/main.cc --nothing`; a
placeholder: `graspflow <command> --help`.
"""

SELF_TEST_EXPECTED = [
    (4, "unknown option '--no-such-option' for 'graspflow label'"),
    (5, "unknown option '-Z' for 'graspflow slurm label'"),
    (7, "unknown option '--bogus' for 'graspflow verify'"),
    (9, "unknown subcommand 'nosuchcommand' of 'graspflow'"),
    (10, "unknown option '--no-such-epochs' for 'graspflow train stability'"),
    (10, "unknown option '--no-such-epochs' for 'graspflow train vae'"),
    (11, "unknown subcommand 'nosuch' of 'graspflow perf'"),
    (15, "unknown option '--no-grid' for 'graspflow render'"),
]


def self_test(help_):
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "fake.md")
        with open(path, "w", encoding="utf-8") as f:
            f.write(SELF_TEST_DOC)
        found = extract(path)
        problems, count = check_files(help_, [path], tmp)
        # The command line itself: exit 1 naming the problems; exit 0 on a page without any.
        good = os.path.join(tmp, "good.md")
        with open(good, "w", encoding="utf-8") as f:
            f.write("`graspflow label --objects DIR -n 5`\n")
        runs = [subprocess.run([sys.executable, os.path.abspath(__file__), "--graspflow",
                                help_.binary, "--root", tmp, page], capture_output=True, text=True)
                for page in (path, good)]
    failures = []
    if runs[0].returncode != 1 or "fake.md:4: unknown option '--no-such-option'" not in runs[0].stdout:
        failures.append(f"a bad page exited {runs[0].returncode}: {runs[0].stdout}{runs[0].stderr}")
    if runs[1].returncode != 0:
        failures.append(f"a good page exited {runs[1].returncode}: {runs[1].stdout}{runs[1].stderr}")
    if count != 12:
        failures.append(f"extracted {count} command lines, expected 12: {found}")
    got = []
    for problem in problems:
        m = re.match(r"^fake\.md:(\d+): (.*) \(in: graspflow .*\)$", problem)
        if not m:
            failures.append(f"problem not named by file and line: {problem}")
            continue
        got.append((int(m.group(1)), m.group(2)))
    if sorted(got) != sorted(SELF_TEST_EXPECTED):
        failures.append("reported:\n  " + "\n  ".join(map(str, sorted(got))) +
                        "\nexpected:\n  " + "\n  ".join(map(str, sorted(SELF_TEST_EXPECTED))))
    if failures:
        print("docs_command_lines self-test FAILED:\n" + "\n".join(failures))
        return 1
    print(f"docs_command_lines self-test: {count} fake command lines, the "
          f"{len(SELF_TEST_EXPECTED)} bad ones reported with file and line; exit 1 on a bad page, "
          f"0 on a good one")
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--graspflow", required=True, help="the graspflow binary")
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        help="the source tree (default: this script's)")
    parser.add_argument("--self-test", action="store_true")
    parser.add_argument("files", nargs="*")
    args = parser.parse_args()
    help_ = Help(args.graspflow)
    if args.self_test:
        return self_test(help_)
    paths = args.files
    if not paths:
        docs = os.path.join(args.root, "docs")
        paths = [os.path.join(args.root, "README.md")] + sorted(
            os.path.join(docs, name) for name in os.listdir(docs) if name.endswith(".md"))
    problems, count = check_files(help_, paths, args.root)
    for problem in problems:
        print(problem)
    print(f"docs_command_lines: {count} command lines in {len(paths)} files, "
          f"{len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
