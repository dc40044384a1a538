#!/usr/bin/env python3
"""files.py BIN DIR SEED COUNT: a seeded mutation fuzz of desliver's file
readers. Valid files of every format desliver reads (point JSON, bounded
and periodic; mesh JSON; .vtu; .node/.ele) are made with BIN itself in
DIR, then COUNT mutants (byte edits, hostile tokens, cut and repeated
spans) go through `validate` and `clean` (inputs) or `stats` and `export`
(meshes). A run passes when BIN exits 0, or 1 with a message that starts
with "desliver:", without a sanitizer report and within 60 s. The same
SEED gives the same mutants, so a failure can be replayed. Prints
"N passed, N failed"; failing mutants are kept in DIR."""
import os
import random
import subprocess
import sys

from mutate import mutate

TOKENS = [b'1e309', b'-1e309', b'NaN', b'nan', b'inf', b'-0', b'1e-320',
          b'[', b']', b'{', b'}', b',', b':', b'"', b'\\u0000', b'\\ud800',
          b'99999999999', b'-1', b'2147483648', b'4294967296', b'0x10',
          b'[[[[[[[[[[[[[[[[', b'null', b'true', b'"periodic":true,',
          b'"box":[0,1,1],', b'"box":[1e308,1,1],', b'"offsets":',
          b'"tetrahedra":', b'\x00', b'\xff\xfe', b'1.7976931348623157e308',
          b'    ', b'\n', b'#', b'1 2 3 4', b'<', b'>', b'</Piece>',
          b'NumberOfCells="999999999"', b'format="binary"', b'Int32',
          b'Float64', b'&amp;', b'9' * 400]


def run(args, timeout=60):
    try:
        return subprocess.run(args, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None


def make_seeds(bin_, d):
    """The valid files the mutants start from, made by the binary."""
    steps = [
        ['gen', 'jittered', '30', '--seed', '3', '-o', 'pts.json'],
        ['gen', 'jittered', '125', '--periodic', '--seed', '3', '-o', 'ptsp.json'],
        ['clean', 'pts.json', '-o', 'mesh.json', '--quiet', '--time-limit', '2'],
        ['clean', 'ptsp.json', '-o', 'meshp.json', '--quiet', '--time-limit', '2'],
        ['clean', 'pts.json', '-o', 'mesh.vtu', '--quiet'],
        ['clean', 'pts.json', '-o', 'mesh.node', '--quiet'],
    ]
    for s in steps:
        s = [bin_] + [os.path.join(d, a) if a.endswith(('.json', '.vtu', '.node'))
                      else a for a in s]
        p = run(s)
        if p is None or p.returncode != 0:
            sys.exit('cannot make the seed files: %s' % ' '.join(s))
    names = ['pts.json', 'ptsp.json', 'mesh.json', 'meshp.json', 'mesh.vtu',
             'mesh.node', 'mesh.ele']
    return {n: open(os.path.join(d, n), 'rb').read() for n in names}


def verdict(p):
    """None when the run is acceptable, else why not."""
    if p is None:
        return 'no answer within 60 s'
    err = p.stderr.decode('utf-8', 'replace')
    if 'Sanitizer' in err or 'runtime error' in err:
        return 'sanitizer: ' + err[:300]
    if p.returncode not in (0, 1):
        return 'exit %d: %s' % (p.returncode, err[:300])
    if p.returncode == 1 and not err.startswith('desliver'):
        return 'refused without a message: ' + err[:300]
    return None


def main(argv):
    bin_, d, seed, count = argv[1], argv[2], int(argv[3]), int(argv[4])
    seeds, rng = make_seeds(bin_, d), random.Random(seed)
    passed = failed = 0
    for k in range(count):
        name = rng.choice(sorted(seeds))
        data = mutate(rng, seeds[name], TOKENS)
        ext = name.split('.', 1)[1]
        f = os.path.join(d, 'm.' + ext)
        open(f, 'wb').write(data)
        if ext in ('node', 'ele'):  # a .node/.ele pair: the other half intact
            other = 'ele' if ext == 'node' else 'node'
            open(os.path.join(d, 'm.' + other), 'wb').write(seeds['mesh.' + other])
        if name.startswith('pts') or (ext == 'node' and rng.random() < 0.5):
            cmds = [['validate', f], ['clean', f, '-o', os.path.join(d, 'o.json'),
                                      '--quiet', '--time-limit', '0.3']]
        else:
            cmds = [['stats', f], ['export', f, '-o', os.path.join(d, 'x.json')]]
        for c in cmds:
            why = verdict(run([bin_] + c))
            if why is None:
                passed += 1
                continue
            failed += 1
            keep = os.path.join(d, 'failed_%d.%s' % (k, ext))
            open(keep, 'wb').write(data)
            print('FAIL mutant %d (%s, seed %d): %s %s' % (k, keep, seed, c[0], why))
    print('fuzz_files: %d passed, %d failed' % (passed, failed))
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
