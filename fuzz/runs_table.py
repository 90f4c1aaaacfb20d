#!/usr/bin/env python3
"""Prints one Markdown table row per target from a campaign's logs (run from fuzz/).

Reads logs/<target>.time (GNU time -v of campaign.sh: wall and CPU time of the fork-mode parent
and its workers), the last `#N: cov: …` status line of logs/<target>.log (executions, coverage,
oom/timeout/crash counts), and counts the files of seeds/<target> + corpus/<target> (before;
pass --before N,N,N,N to override) and corpus/<target> (after cmin).
"""

import re
import sys
from pathlib import Path

TARGETS = ["scene_xml", "obj", "ply", "texture"]


def time_fields(path):
    t = {}
    for line in Path(path).read_text().splitlines():
        k, _, v = line.strip().rpartition(": ")
        t[k] = v
    wall = t.get("Elapsed (wall clock) time (h:mm:ss or m:ss)", "?")
    cpu = float(t.get("User time (seconds)", 0)) + float(t.get("System time (seconds)", 0))
    rss = int(t.get("Maximum resident set size (kbytes)", 0)) // 1024
    return wall, cpu, rss


def last_status(path):
    last = None
    for line in Path(path).read_text(errors="replace").splitlines():
        if re.match(r"#\d+: cov:", line):
            last = line
    if last is None:
        return {}
    m = re.match(
        r"#(\d+): cov: (\d+) ft: (\d+) corp: (\d+) exec/s: (\d+) "
        r"oom/timeout/crash: (\d+)/(\d+)/(\d+) time: (\d+)s",
        last,
    )
    keys = ["execs", "cov", "ft", "corp", "exec_s", "oom", "timeout", "crash", "time"]
    return dict(zip(keys, map(int, m.groups()))) if m else {}


def files(d):
    p = Path(d)
    return sorted(x for x in p.iterdir() if x.is_file()) if p.is_dir() else []


def main():
    print("| target | wall | CPU s | execs | exec/s (wall) | cov / ft | corpus in → grown → cmin (files, KiB) | oom/timeout/crash (events) | artifacts |")
    print("|---|---|---|---|---|---|---|---|---|")
    for t in TARGETS:
        wall, cpu, _ = time_fields(f"logs/{t}.time")
        s = last_status(f"logs/{t}.log")
        grown = files(f"corpus-work/{t}")
        after = files(f"corpus/{t}")
        kib = lambda fs: sum(f.stat().st_size for f in fs) // 1024
        arts = len(files(f"artifacts/{t}"))
        print(
            f"| {t} | {wall} | {cpu:.0f} | {s.get('execs', '?')} | "
            f"{s.get('execs', 0) // max(s.get('time', 1), 1)} | {s.get('cov', '?')} / {s.get('ft', '?')} | "
            f"{len(files(f'seeds/{t}'))} seeds → {len(grown)} ({kib(grown)}) → {len(after)} ({kib(after)}) | "
            f"{s.get('oom', '?')}/{s.get('timeout', '?')}/{s.get('crash', '?')} | {arts} |"
        )


if __name__ == "__main__":
    sys.exit(main())
