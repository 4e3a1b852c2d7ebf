#!/usr/bin/env python3
"""Summarises files of per-run rows (`scripts/standing_runs.sh`, `scripts/one_frame_statics.py`): the mean and
lowest accuracy and the runs under 98% in each; with two files, the runs whose accuracy differs between them.
Usage: scripts/summarise_runs.py BEFORE.md [AFTER.md]"""
import signal
import sys

signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # quiet when piped into head


def runs(path):
    out = {}
    header = None
    for line in open(path):
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if cells[0] == 'trial':
            header = cells
            continue
        if header is None or len(cells) != len(header):
            continue
        row = dict(zip(header, cells))
        key = (row['trial'], row['protocol'], row.get('seed', ''))
        out[key] = float(row['accuracy %'])
    return out


def main():
    files = sys.argv[1:]
    tables = [runs(f) for f in files]
    for f, t in zip(files, tables):
        v = list(t.values())
        print(f'{f}: {len(v)} runs, mean {sum(v) / len(v):.3f}%, lowest {min(v):.2f}%, '
              f'under 98%: {sum(x < 98 for x in v)}')
    if len(tables) == 2:
        for key in tables[0]:
            a, b = tables[0][key], tables[1].get(key)
            if b is not None and a != b:
                print(f'  {" ".join(key)}: {a:.2f} -> {b:.2f}')


if __name__ == '__main__':
    main()
