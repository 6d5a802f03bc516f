#!/usr/bin/env bash
# The checksums of the CSV and audio files gearbench writes (docs/io.md "Checksums and
# corruption"): a CSV ends with '# gearbench-crc32 = HEX', a WAV or FLAC's sidecar ends
# with the audio's CRC-32 and size and its own lines' CRC; a flipped byte in any of them
# is exit 65 naming the file, the files as written read the samples of the source, the
# files stay readable by numpy and scipy, and a CSV from numpy (no trailer) still reads.
source "$(dirname "$0")/lib.sh"

expect 0 "simulate 0.1 s -> HDF5" -- "$G" simulate --duration 0.1 --quiet -o sim.h5
expect 0 "simulate 0.1 s -> CSV" -- "$G" simulate --duration 0.1 --quiet -o sim.csv
tail -1 sim.csv | grep -Eq '^# gearbench-crc32 = [0-9a-f]{8}$' || fail "sim.csv does not end with its checksum"
grep -qxF '# checksum = crc32 of every byte before the last line' sim.csv || fail "sim.csv lacks the checksum directive"
C=--channels=tach_worm,tach_gear,te,mesh_force,bearing_gear_y
expect 0 "info -> WAV" -- "$G" info sim.h5 $C -o sim.wav
expect 0 "info -> FLAC" -- "$G" info sim.h5 $C -o sim.flac
tail -1 sim.wav.channels | grep -Eq '^# gearbench-crc32 audio=[0-9a-f]{8} bytes=[0-9]+ sidecar=[0-9a-f]{8}$' ||
    fail "sim.wav.channels does not end with its checksum line"

# as written: the same samples as the HDF5 original (CSV %.17g and double WAV exactly)
expect 0 "CSV as written -> HDF5" -- "$G" info sim.csv -o csv.h5 --deflate 0
expect 0 "WAV as written -> HDF5" -- "$G" info sim.wav -o wav.h5 --deflate 0
expect 0 "FLAC as written reads" -- "$G" info sim.flac
"$PY" - <<'PYEOF' && pass "CSV and WAV: the samples of the original, bit for bit" || fail "samples differ"
import h5py, numpy as np
o = h5py.File('sim.h5', 'r')['channels']
for name, sub in (('csv.h5', None), ('wav.h5', ['tach_worm', 'tach_gear', 'te', 'mesh_force', 'bearing_gear_y'])):
    c = h5py.File(name, 'r')['channels']
    for k in (sub or list(o)):
        assert np.array_equal(o[k][()], c[k][()]), (name, k)
PYEOF

# other tools read them: numpy (comments='#'), scipy's WAV reader
"$PY" - <<'PYEOF' && pass "numpy reads the CSV, scipy the WAV" || fail "numpy/scipy cannot read them"
import numpy as np, scipy.io.wavfile as w, h5py
lines = open('sim.csv').read().splitlines()
hdr = next(i for i, l in enumerate(lines) if l.startswith('time_s'))
a = np.loadtxt('sim.csv', delimiter=',', comments='#', skiprows=hdr + 1)
o = h5py.File('sim.h5', 'r')['channels']
assert a.shape == (2560, 14), a.shape
assert np.array_equal(a[:, 1 + lines[hdr].split(',')[1:].index('te')], o['te'][()])
rate, x = w.read('sim.wav')
assert rate == 25600 and x.shape == (2560, 5), x.shape
names = [l.split()[0] for l in open('sim.wav.channels') if not l.startswith('#')]
assert np.array_equal(x[:, names.index('te')], o['te'][()])
PYEOF

# one flipped bit: exit 65 naming the file
flip() {   # FILE OFFSET_FRACTION BIT OUT
    "$PY" -c "import sys
b = bytearray(open(sys.argv[1], 'rb').read()); b[int(len(b) * float(sys.argv[2]))] ^= 1 << int(sys.argv[3])
open(sys.argv[4], 'wb').write(b)" "$@"
}
flip sim.csv 0.5 0 bad.csv
expect 65 "a flipped bit in the CSV's rows" -- "$G" info bad.csv
stderr_has "'bad.csv'"
flip sim.csv 0.001 2 bad2.csv
expect 65 "a flipped bit in the CSV's comments" -- "$G" info bad2.csv
stderr_has "'bad2.csv': checksum mismatch: the file is corrupt"
head -n 200 sim.csv > cut.csv
expect 65 "a CSV cut short (its rows whole)" -- "$G" info cut.csv
stderr_has "'cut.csv' is truncated"
for f in wav flac; do
    flip sim.$f 0.6 3 bad.$f
    cp sim.$f.channels bad.$f.channels
    expect 65 "a flipped bit in the $f audio" -- "$G" tsa bad.$f --tach tach_worm --json
    stderr_has "'bad.$f': checksum mismatch: the file is corrupt"
    cp sim.$f bad2.$f
    flip sim.$f.channels 0.3 1 bad2.$f.channels
    expect 65 "a flipped bit in the $f sidecar" -- "$G" info bad2.$f
    stderr_has "bad2.$f.channels"
done

# a CSV from numpy (no directive, no trailer) reads as before
"$PY" - <<'PYEOF' || fail "numpy could not write"
import numpy as np
t = np.arange(1000) / 1000.0
np.savetxt('np.csv', np.column_stack([t, np.sin(t)]), delimiter=',', header='time_s,a', comments='# numpy\n')
PYEOF
expect 0 "a CSV written by numpy.savetxt" -- "$G" info np.csv --json
check "its 1000 samples" "assert d['channels'][0]['length'] == 1000, d['channels'][0]"

[ "$failures" -eq 0 ] || exit 1
