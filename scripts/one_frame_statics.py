#!/usr/bin/env python3
"""A check that standing templates generalise beyond the two static trials of ../shared/data.

For each of eight labelled motion trials, a stand-in static trial is made from its fullest frame repeated 30 times
with 0.5 mm of Gaussian noise per coordinate (seeded), calibrated into a standing template, and the trial is then
labelled against it with `swarmlabel eval` (clean and soma, turned about the vertical, each seed of SEEDS). A
frame of a walk or a dance is a harder "static" than a lab's standing pose: the arms may be anywhere, and the
proximity groups of a static calibration join what the pose puts side by side. Prints one markdown row per run.

Usage: scripts/one_frame_statics.py [SEEDS] > runs.md   (SEEDS an `eval --seed` list, default 1-10; standard
library only; uses target/release/swarmlabel, built by `cargo build --release -p swarmlabel`)."""
import csv
import os
import random
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, 'target', 'release', 'swarmlabel')
DATA = os.environ.get('SWARMLABEL_DATA', os.path.join(ROOT, '..', 'shared', 'data'))
TRIALS = [
    'opensim-core--OpenSim__Tests__shared__walking5.c3d',
    'pyorerun--examples__c3d__Running_0002.c3d',
    'kineticstoolkit--data__kinematics_tennis_serve.c3d',
    'BTKData--Input__TRCSamples__MOTEK__ballet_reduced.trc',
    'opensim-core--OpenSim__Common__Test__dataWithNaNsWithSpaces.trc',
    'pyomeca--tests__data__markers_analogs.c3d',
    'BTKData--Input__C3DSamples__PiG__PiG_Motion-FlatFoot-Full.c3d',
    'biomechzoo-mcgill--HC002D__Straight__HC002D06.c3d',
]


def run(*args):
    return subprocess.run([BIN, *args], capture_output=True, text=True)


def main():
    seeds = sys.argv[1] if len(sys.argv) > 1 else '1-10'
    rng = random.Random(7)
    header_done = False
    with tempfile.TemporaryDirectory() as tmp:
        for name in TRIALS:
            trial = os.path.join(DATA, 'trials', name)
            base = name.split('__')[-1].rsplit('.', 1)[0]
            full = os.path.join(tmp, base + '.csv')
            if run('convert', trial, '-o', full, '--force').returncode:
                print(f'| {base} | convert failed |')
                continue
            with open(full, newline='') as fh:
                rows = list(csv.reader(fh))
            header, frames = rows[0], rows[1:]
            fullest = max(frames, key=lambda r: sum(1 for x in r[2:] if x != ''))
            at = [float(x) if x != '' else None for x in fullest[2:]]
            static = os.path.join(tmp, base + '_static.csv')
            with open(static, 'w', newline='') as fh:
                w = csv.writer(fh)
                w.writerow(header)
                for f in range(30):
                    w.writerow([f + 1, f / 100] +
                               ['' if v is None else '%.3f' % (v + rng.gauss(0, 0.5)) for v in at])
            trc = os.path.join(tmp, base + '_static.trc')
            template = os.path.join(tmp, base + '.toml')
            if run('convert', static, '-o', trc, '--force').returncode or \
                    run('calibrate', trc, '-o', template, '--force').returncode:
                print(f'| {base} | calibration failed |')
                continue
            out = run('eval', trial, '--template', template, '--protocol', 'clean,soma', '--rotate', 'yaw',
                      '--seed', seeds)
            for line in out.stdout.splitlines():
                if not line.startswith('| ') or line.startswith('|---'):
                    continue
                if line.startswith('| trial'):
                    if header_done:
                        continue
                    header_done = True
                print(line, flush=True)


if __name__ == '__main__':
    main()
