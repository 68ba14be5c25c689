"""The figures the README and the user guide quote are what their commands print today.

Every ```console block of README.md and docs/guide.md is run: its `$ ` lines (a trailing `\\`
continues a command) one after the other in bash, in one fresh folder, with this environment's
`python`, `dlpm-cosim` and `fmpy` first on the PATH (the package and the FMUs this test run has
built). The lines below a command are its expected output, in order among the lines it prints
(`...` alone stands for lines not quoted; a line ending in `...` is matched on its beginning).
The text between the numbers must be the same and every number the same at the digits it is
printed with: a quoted 0.99989 fails when the command prints 0.99990, and 0.98 accepts 0.98012.
The paper's tables (between `<!-- tables -->` and `<!-- /tables -->` in the README) are not
console blocks: they come from `reproduce`, minutes of runs, and are checked by its own tests."""
import os
import pathlib
import re
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent
DOCS = ("README.md", "docs/guide.md")
NUM = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def console_blocks(text):
    """[(first line number, [(command, [expected lines])])] of the ```console blocks of `text`."""
    blocks, lines = [], text.splitlines()
    k = 0
    while k < len(lines):
        if lines[k].strip() == "```console":
            start, body, k = k + 1, [], k + 1
            while lines[k].strip() != "```":
                body.append(lines[k])
                k += 1
            steps = []
            it = iter(body)
            for line in it:
                if line.startswith("$ "):
                    cmd = line[2:]
                    while cmd.endswith("\\"):
                        cmd = cmd[:-1] + " " + next(it).strip()
                    steps.append((cmd, []))
                elif steps:
                    steps[-1][1].append(line.rstrip())
            blocks.append((start, steps))
        k += 1
    return blocks


def same_at_printed_digits(quoted, printed):
    q, p = float(quoted), float(printed)
    mantissa = quoted.lower().split("e")[0]
    if "e" in quoted.lower():  # significant digits of the quoted mantissa
        digits = len(mantissa.lstrip("+-").replace(".", "").lstrip("0")) or 1
        return q == float(f"{p:.{digits - 1}e}")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return abs(round(p, decimals) - q) <= 1e-9 * max(1.0, abs(q))


def line_matches(expected, actual):
    prefix = expected.endswith("...")
    e = expected[:-3].rstrip() if prefix else expected
    e_text, e_nums = NUM.split(e), NUM.findall(e)
    a_text, a_nums = NUM.split(actual), NUM.findall(actual)
    if len(a_nums) < len(e_nums) or (not prefix and len(a_nums) != len(e_nums)):
        return False
    n = len(e_nums)
    if e_text[:n] != a_text[:n]:
        return False
    last_ok = a_text[n].startswith(e_text[n]) if prefix else a_text[n] == e_text[n]
    return last_ok and all(same_at_printed_digits(q, p) for q, p in zip(e_nums, a_nums))


def unmatched(expected, output):
    """The first expected line not found, in order, among the lines of `output`; None if all are."""
    lines = output.splitlines()
    at = 0
    for e in expected:
        if e.strip() in ("", "..."):
            continue
        while at < len(lines) and not line_matches(e, lines[at]):
            at += 1
        if at == len(lines):
            return e
        at += 1
    return None


def test_the_readme_is_at_most_12000_characters():
    assert len((REPO / "README.md").read_text()) <= 12000


def test_the_matching_fails_when_a_printed_digit_drifts():
    assert line_matches("air gap 0.99989 mm", "air gap 0.99989 mm")
    assert not line_matches("air gap 0.99989 mm", "air gap 0.99990 mm")
    assert line_matches("air gap 0.98 mm; ...", "air gap 0.98012 mm; pose x 1")
    assert not line_matches("air gap 0.98 mm", "air gap 0.97012 mm")
    assert not line_matches("air gap 0.98 mm", "gap 0.98 mm")
    assert line_matches("q 1.67e-09", "q 1.6712e-09") and not line_matches("q 1.67e-09", "q 1.66e-09")
    assert unmatched(["a 1", "...", "b 2"], "a 1\nx\nb 2") is None
    assert unmatched(["b 2", "a 1"], "a 1\nb 2") == "a 1"


@pytest.mark.parametrize("doc", DOCS)
def test_each_console_block_prints_the_figures_it_quotes(doc, tmp_path):
    blocks = console_blocks((REPO / doc).read_text())
    assert blocks, f"{doc}: no console block"
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([os.path.dirname(sys.executable), env.get("PATH", "")])
    for line, steps in blocks:
        for cmd, expected in steps:
            out = subprocess.run(["bash", "-c", cmd], cwd=tmp_path, env=env, capture_output=True, text=True,
                                 timeout=900)
            print(f"{doc}:{line}: $ {cmd}\n{out.stdout}{out.stderr}")
            assert out.returncode == 0, f"{doc}:{line}: `{cmd}` exited {out.returncode}:\n{out.stderr}"
            missing = unmatched(expected, out.stdout + out.stderr)
            assert missing is None, f"{doc}:{line}: `{cmd}` did not print\n  {missing}\nbut:\n{out.stdout}"
