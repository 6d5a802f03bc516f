#!/usr/bin/env python3
"""TDMS files for the tests, written with numpy and struct after NI's published
"TDMS File Format Internal Structure" (independent of gearbench's C reader), and a
small reader of the same rules for comparing real files.

usage:
  write_tdms_fixtures.py fixtures DIR [N]   the test files (fixtures() below) in DIR,
                                            N values per typed channel and chunk (300)
  write_tdms_fixtures.py from-h5 IN.h5 OUT.tdms [interleaved] [float32] [segments N]
                                            a gearbench HDF5 recording as TDMS
  write_tdms_fixtures.py dump FILE.tdms     print each channel: name, count, rate,
                                            unit, sum, first values (JSON)

Values of the typed channels are exact in every type: value k of an integer channel
is (k % 100) - 50 (signed) or k % 200 (unsigned), of a float channel (k - 500) / 8.
"""
import json
import struct
import sys

import numpy as np

TOC_META, TOC_NEWOBJ, TOC_RAW = 1 << 1, 1 << 2, 1 << 3
TOC_INTERLEAVED, TOC_BIGENDIAN, TOC_DAQMX = 1 << 5, 1 << 6, 1 << 7
T_I8, T_I16, T_I32, T_I64, T_U8, T_U16, T_U32, T_U64, T_F32, T_F64 = range(1, 11)
T_EXT, T_STRING, T_BOOL, T_TIME = 11, 0x20, 0x21, 0x44
DTYPE = {T_I8: 'i1', T_I16: 'i2', T_I32: 'i4', T_I64: 'i8', T_U8: 'u1', T_U16: 'u2',
         T_U32: 'u4', T_U64: 'u8', T_F32: 'f4', T_F64: 'f8', T_BOOL: 'u1',
         0x19: 'f4', 0x1A: 'f8'}
CODE = {v: k for k, v in DTYPE.items() if k not in (T_BOOL, 0x19, 0x1A)}
# the DAQmx scaler's own type enumeration (not the TDS type codes)
DAQMX_TYPE = {0: 'u1', 1: 'i1', 2: 'u2', 3: 'i2', 4: 'u4', 5: 'i4', 6: 'u8', 7: 'i8', 8: 'f4', 9: 'f8'}
DAQMX_I16 = 3
STRUCT = {T_I8: 'b', T_I16: 'h', T_I32: 'i', T_I64: 'q', T_U8: 'B', T_U16: 'H', T_U32: 'I',
          T_U64: 'Q', T_F32: 'f', T_F64: 'd', T_BOOL: 'B'}


def typed_values(dtype, n, k0=0):
    k = np.arange(k0, k0 + n)
    if dtype[0] == 'f':
        return ((k - 500) / 8.0).astype(dtype)
    if dtype[0] == 'i':
        return ((k % 100) - 50).astype(dtype)
    return (k % 200).astype(dtype)


def path(*names):
    return '/' + '/'.join("'" + s.replace("'", "''") + "'" for s in names)


class Obj:
    """An object of one segment's metadata: index None (0xFFFFFFFF), 'same'
    (0x00000000), (type, count), or ('daqmx', scaler_type, byte_offset, widths, count)."""

    def __init__(self, p, index=None, props=()):
        self.path, self.index, self.props = p, index, list(props)


def enc_str(e, s):
    b = s.encode('utf-8') if isinstance(s, str) else s
    return struct.pack(e + 'I', len(b)) + b


def enc_prop(e, name, code, value):
    out = enc_str(e, name) + struct.pack(e + 'I', code)
    if code == T_STRING:
        return out + enc_str(e, value)
    if code == T_TIME:
        sec, frac = value
        return out + (struct.pack(e + 'Qq', frac, sec) if e == '<' else struct.pack(e + 'qQ', sec, frac))
    return out + struct.pack(e + STRUCT[code], value)


def enc_meta(e, objs):
    out = struct.pack(e + 'I', len(objs))
    for o in objs:
        out += enc_str(e, o.path)
        if o.index is None:
            out += struct.pack(e + 'I', 0xFFFFFFFF)
        elif o.index == 'same':
            out += struct.pack(e + 'I', 0)
        elif o.index[0] == 'daqmx':
            _, stype, offset, widths, count = o.index
            out += struct.pack(e + 'IIIQI', 0x1269, 0xFFFFFFFF, 1, count, 1)
            out += struct.pack(e + 'IIIII', stype, 0, offset, 0, 0)
            out += struct.pack(e + 'I', len(widths)) + b''.join(struct.pack(e + 'I', w) for w in widths)
        elif o.index[0] == T_STRING:
            _, count, nbytes = o.index
            out += struct.pack(e + 'IIIQQ', 28, T_STRING, 1, count, nbytes)
        else:
            code, count = o.index
            out += struct.pack(e + 'IIIQ', 20, code, 1, count)
        out += struct.pack(e + 'I', len(o.props))
        for name, code, value in o.props:
            out += enc_prop(e, name, code, value)
    return out


def segment(toc, objs, raw, big=False, next_offset=None, raw_offset=None):
    e = '>' if big else '<'
    if big:
        toc |= TOC_BIGENDIAN
    meta = enc_meta(e, objs) if toc & TOC_META else b''
    nxt = len(meta) + len(raw) if next_offset is None else next_offset
    roff = len(meta) if raw_offset is None else raw_offset
    return b'TDSm' + struct.pack('<I', toc) + struct.pack(e + 'IQQ', 4713, nxt, roff) + meta + raw


def chan_props(rate, unit='', extra=()):
    p = [('wf_increment', T_F64, 1.0 / rate), ('wf_start_offset', T_F64, 0.0),
         ('unit_string', T_STRING, unit)]
    return p + list(extra)


ROOT_PROPS = [('name', T_STRING, 'fixture'), ('author', T_STRING, "O'Brien"),
              ('i8', T_I8, -5), ('i16', T_I16, -300), ('i32', T_I32, -70000),
              ('i64', T_I64, -(1 << 40)), ('u8', T_U8, 200), ('u16', T_U16, 60000),
              ('u32', T_U32, 4000000000), ('u64', T_U64, 1 << 50), ('f32', T_F32, 0.25),
              ('f64', T_F64, 1200.5), ('flag', T_BOOL, 1),
              ('start', T_TIME, (3786912000 + 3600, 1 << 63))]   # 2024-01-01T01:00:00.5Z


def typed_group(n, group='g'):
    """Objects and per-type arrays of a segment holding one channel per numeric type."""
    objs, arrays = [Obj('/', None, ROOT_PROPS), Obj(path(group), None, [('rig', T_STRING, 'A')])], []
    for i, dt in enumerate(['i1', 'i2', 'i4', 'i8', 'u1', 'u2', 'u4', 'u8', 'f4', 'f8']):
        extra = [('ppr', T_I32, 25)] if dt == 'f8' else []
        objs.append(Obj(path(group, dt), (CODE[dt], n), chan_props(1000.0 * (i + 1), 'V', extra)))
        arrays.append(typed_values(dt, n))
    return objs, arrays


def contiguous(arrays, e='<'):
    return b''.join(a.astype(a.dtype.newbyteorder(e)).tobytes() for a in arrays)


def interleaved(arrays, e='<'):
    n = len(arrays[0])
    rec = np.empty(n, dtype=[('c%d' % i, a.dtype.newbyteorder(e)) for i, a in enumerate(arrays)])
    for i, a in enumerate(arrays):
        rec['c%d' % i] = a
    return rec.tobytes()


def write(name, data):
    with open(name, 'wb') as f:
        f.write(data)


def fixtures(d, n=300):
    # contiguous, two chunks in the segment (values 0..299, then 300..599)
    objs, a1 = typed_group(n)
    a2 = [typed_values(a.dtype.str[1:], n, n) for a in a1]
    write(d + '/contiguous.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW, objs,
                                          contiguous(a1) + contiguous(a2)))
    # interleaved, two chunks
    write(d + '/interleaved.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW | TOC_INTERLEAVED, objs,
                                           interleaved(a1) + interleaved(a2)))
    # big-endian, contiguous and interleaved
    write(d + '/bigendian.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW, objs,
                                         contiguous(a1, '>') + contiguous(a2, '>'), big=True) +
          segment(TOC_RAW | TOC_INTERLEAVED, [], interleaved([typed_values(a.dtype.str[1:], n, 2 * n)
                                                              for a in a1], '>'), big=True))
    # incremental metadata: segment 1 lists a and b; segment 2 (new-object-list clear)
    # repeats a with index 0x00000000, adds c, and sets a property of b; segment 3 has
    # no metadata at all (same objects, same indexes); segment 4 drops b (index
    # 0xFFFFFFFF). a: 0..39, b: 100.., c: 1000..
    k = lambda base, lo, hi: np.arange(base + lo, base + hi, dtype='f8')
    s1 = segment(TOC_META | TOC_NEWOBJ | TOC_RAW,
                 [Obj('/', None, [('test', T_STRING, 'incremental')]), Obj(path('g')),
                  Obj(path('g', 'a'), (T_F64, 10), chan_props(100.0, 'm/s^2')),
                  Obj(path('g', 'b'), (T_F64, 5), chan_props(50.0, 'N'))],
                 contiguous([k(0, 0, 10), k(100, 0, 5)]))
    s2 = segment(TOC_META | TOC_RAW,
                 [Obj(path('g', 'a'), 'same'), Obj(path('g', 'b'), 'same', [('unit_string', T_STRING, 'kN')]),
                  Obj(path('g', 'c'), (T_I16, 4), chan_props(10.0))],
                 contiguous([k(0, 10, 20), k(100, 5, 10), np.arange(1000, 1004, dtype='i2')]))
    s3 = segment(TOC_RAW, [], contiguous([k(0, 20, 30), k(100, 10, 15), np.arange(1004, 1008, dtype='i2')]))
    s4 = segment(TOC_META | TOC_RAW, [Obj(path('g', 'b'), None)],
                 contiguous([k(0, 30, 40), np.arange(1008, 1012, dtype='i2')]))
    write(d + '/incremental.tdms', s1 + s2 + s3 + s4)
    # int16 without scaling, and int16 with a linear NI scale (2 * raw + 1) chained
    # into a polynomial (1 + 0.5 x + 0.25 x^2)
    raw = np.arange(-5, 5, dtype='i2')
    scale = [('NI_Scaling_Status', T_STRING, 'unscaled'), ('NI_Number_Of_Scales', T_U32, 2),
             ('NI_Scale[0]_Scale_Type', T_STRING, 'Linear'), ('NI_Scale[0]_Linear_Slope', T_F64, 2.0),
             ('NI_Scale[0]_Linear_Y_Intercept', T_F64, 1.0),
             ('NI_Scale[1]_Scale_Type', T_STRING, 'Polynomial'),
             ('NI_Scale[1]_Polynomial_Coefficients_Size', T_U32, 3),
             ('NI_Scale[1]_Polynomial_Coefficients[0]', T_F64, 1.0),
             ('NI_Scale[1]_Polynomial_Coefficients[1]', T_F64, 0.5),
             ('NI_Scale[1]_Polynomial_Coefficients[2]', T_F64, 0.25),
             ('NI_Scale[1]_Polynomial_Input_Source', T_U32, 0)]
    write(d + '/int16.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW,
                                     [Obj('/'), Obj(path('g')),
                                      Obj(path('g', 'counts'), (T_I16, 10), chan_props(1000.0, 'V')),
                                      Obj(path('g', 'scaled'), (T_I16, 10), chan_props(1000.0, 'V', scale))],
                                     contiguous([raw, raw])))
    # several groups: x in two groups (named group/x), y unique; strings, timestamps
    # and a property-only object are left out
    strs = [b'ab', b'', b'cde']
    offs = np.cumsum([len(s) for s in strs]).astype('<u4').tobytes()
    stamps = np.zeros(3, dtype=[('f', '<u8'), ('s', '<i8')]).tobytes()
    write(d + '/groups.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW,
                                      [Obj('/'), Obj(path('one'), None, [('speed_rpm', T_F64, 1500.0)]),
                                       Obj(path('one', 'x'), (T_F64, 3), chan_props(10.0)),
                                       Obj(path('one', 'label'), (T_STRING, 3, len(offs) + 5)),
                                       Obj(path('two')),
                                       Obj(path('two', 'x'), (T_F32, 3), chan_props(20.0)),
                                       Obj(path('two', 'when'), (T_TIME, 3), chan_props(20.0)),
                                       Obj(path('two', 'y'), (T_U8, 3), chan_props(30.0)),
                                       Obj(path('two', 'notes'), None, [('text', T_STRING, 'no data')])],
                                      contiguous([np.array([1.0, 2.0, 3.0])]) + offs + b''.join(strs) +
                                      contiguous([np.array([4, 5, 6], 'f4')]) + stamps +
                                      np.array([7, 8, 9], 'u1').tobytes()))
    # an incomplete write: the second segment's next-segment offset is all ones and
    # its data stops inside the second of its chunks (contiguous: a gets 8 + 5, b 8 + 0)
    t1 = segment(TOC_META | TOC_NEWOBJ | TOC_RAW,
                 [Obj('/'), Obj(path('g')), Obj(path('g', 'a'), (T_F64, 8), chan_props(100.0)),
                  Obj(path('g', 'b'), (T_F64, 8), chan_props(100.0))],
                 contiguous([k(0, 0, 8), k(100, 0, 8)]))
    t2 = segment(TOC_RAW, [], contiguous([k(0, 8, 16), k(100, 8, 16), k(0, 16, 21)]),
                 next_offset=0xFFFFFFFFFFFFFFFF)
    write(d + '/truncated.tdms', t1 + t2)
    # the same cut in interleaved data: 8 whole rows, then a row and a half
    t3 = segment(TOC_RAW | TOC_INTERLEAVED, [], interleaved([k(0, 8, 16), k(100, 8, 16)]) +
                 interleaved([k(0, 16, 17), k(100, 16, 17)]) + k(0, 17, 18).tobytes(),
                 next_offset=0xFFFFFFFFFFFFFFFF)
    write(d + '/truncated_interleaved.tdms', t1 + t3)
    # a whole file cut short afterwards (a copy): the last segment announces more bytes
    # than the file holds
    t4 = segment(TOC_RAW, [], contiguous([k(0, 8, 16), k(100, 8, 16)]))
    write(d + '/cut_short.tdms', t1 + t4[:-5])
    # DAQmx raw data: two int16 channels in one raw buffer of width 4 (offsets 0 and 2),
    # with a polynomial scale (counts to volts: 0.001 x + 0.5) on the first
    cnt = 6
    a = np.arange(cnt, dtype='<i2') * 100
    b = -np.arange(cnt, dtype='<i2')
    buf = np.empty(cnt, dtype=[('a', '<i2'), ('b', '<i2')])
    buf['a'], buf['b'] = a, b
    poly = [('NI_Scaling_Status', T_STRING, 'unscaled'), ('NI_Number_Of_Scales', T_U32, 1),
            ('NI_Scale[0]_Scale_Type', T_STRING, 'Polynomial'),
            ('NI_Scale[0]_Polynomial_Coefficients_Size', T_U32, 2),
            ('NI_Scale[0]_Polynomial_Coefficients[0]', T_F64, 0.5),
            ('NI_Scale[0]_Polynomial_Coefficients[1]', T_F64, 0.001)]
    write(d + '/daqmx.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW | TOC_DAQMX,
                                     [Obj('/'), Obj(path('Dev1')),
                                      Obj(path('Dev1', 'ai0'), ('daqmx', DAQMX_I16, 0, [4], cnt),
                                          chan_props(1000.0, 'V', poly)),
                                      Obj(path('Dev1', 'ai1'), ('daqmx', DAQMX_I16, 2, [4], cnt),
                                          chan_props(1000.0, 'V'))],
                                     buf.tobytes()))
    # an extended-precision channel beside a double one
    write(d + '/extended.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW,
                                        [Obj('/'), Obj(path('g')),
                                         Obj(path('g', 'd'), (T_F64, 2), chan_props(10.0)),
                                         Obj(path('g', 'e'), (T_EXT, 2), chan_props(10.0))],
                                        contiguous([np.array([1.0, 2.0])]) + bytes(32)))
    # no wf_increment: the rate must be given
    write(d + '/norate.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW,
                                      [Obj('/'), Obj(path('g')), Obj(path('g', 'v'), (T_F64, 2))],
                                      contiguous([np.array([1.0, 2.0])])))
    # the index file that LabVIEW writes beside a .tdms
    good = open(d + '/contiguous.tdms', 'rb').read()
    write(d + '/contiguous.tdms_index', b'TDSh' + good[4:28])
    # ---- bad input, each with the message the reader must give ----
    one = [Obj('/'), Obj(path('g')), Obj(path('g', 'v'), (T_F64, 4), chan_props(10.0))]
    ok = segment(TOC_META | TOC_NEWOBJ | TOC_RAW, one, contiguous([np.arange(4.0)]))
    write(d + '/bad_leadin.tdms', ok + ok[:20])
    write(d + '/bad_rawoffset.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW, one,
                                             contiguous([np.arange(4.0)]), raw_offset=1 << 40))
    big = [Obj('/'), Obj(path('g')), Obj(path('g', 'v'), (T_F64, 1 << 60), chan_props(10.0))]
    write(d + '/bad_count.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW, big, contiguous([np.arange(4.0)])))
    bad_type = enc_meta('<', one).replace(struct.pack('<IIIQ', 20, T_F64, 1, 4), struct.pack('<IIIQ', 20, 0x77, 1, 4))
    write(d + '/bad_type.tdms', b'TDSm' + struct.pack('<IIQQ', TOC_META | TOC_NEWOBJ | TOC_RAW, 4713,
                                                      len(bad_type) + 32, len(bad_type)) + bad_type + bytes(32))
    # 10001 distinct properties on one object (refused), and one property set 50000 times
    many = [Obj('/', None, [('p%d' % i, T_U8, 1) for i in range(10001)])]
    write(d + '/bad_props.tdms', segment(TOC_META | TOC_NEWOBJ, many, b''))
    same = [Obj('/', None, [('p', T_U32, i) for i in range(50000)])] + one[1:]
    write(d + '/same_prop.tdms', segment(TOC_META | TOC_NEWOBJ | TOC_RAW, same, contiguous([np.arange(4.0)])))
    meta = enc_meta('<', [Obj('/', None, [('title', T_STRING, 'x')])])
    meta = meta[:-5] + struct.pack('<I', 1 << 31) + b'x'   # the string claims 2 GiB
    write(d + '/bad_string.tdms', b'TDSm' + struct.pack('<IIQQ', TOC_META | TOC_NEWOBJ, 4713,
                                                        len(meta), len(meta)) + meta)


def from_h5(src, dst, inter=False, f32=False, segments=1):
    """A gearbench HDF5 recording as TDMS: group 'bench', one channel per dataset, its
    data split into `segments` segments (the later ones without metadata)."""
    import h5py
    with h5py.File(src, 'r') as f:
        names = list(f['channels'].keys())
        chans = []
        for nm in names:
            ds = f['channels'][nm]
            unit = ds.attrs.get('unit', b'')
            unit = unit.decode() if isinstance(unit, bytes) else str(unit)
            chans.append((nm, np.asarray(ds[...], dtype='f4' if f32 else 'f8'),
                          float(ds.attrs['sample_rate']), unit, int(ds.attrs.get('ppr', 0))))
        meta = []
        if 'meta' in f:
            for key, v in f['meta'].attrs.items():
                if isinstance(v, (bytes, str)):
                    meta.append((key, T_STRING, v.decode() if isinstance(v, bytes) else v))
                else:
                    meta.append((key, T_F64, float(v)))
    n = len(chans[0][1])
    if inter and any(len(c[1]) != n for c in chans):
        raise SystemExit('interleaved needs channels of one length')
    code = T_F32 if f32 else T_F64
    out, prev = b'', None
    for s in range(segments):
        lo = [(len(c[1]) * s) // segments for c in chans]
        hi = [(len(c[1]) * (s + 1)) // segments for c in chans]
        counts = [b - a for a, b in zip(lo, hi)]
        parts = [c[1][a:b] for c, a, b in zip(chans, lo, hi)]
        toc = TOC_RAW | (TOC_INTERLEAVED if inter else 0)
        objs = []
        if s == 0:
            toc |= TOC_META | TOC_NEWOBJ
            objs = [Obj('/', None, meta), Obj(path('bench'))]
            objs += [Obj(path('bench', nm), (code, m), chan_props(fs, unit, [('ppr', T_I32, ppr)]))
                     for (nm, x, fs, unit, ppr), m in zip(chans, counts)]
        elif counts != prev:   # new counts: incremental metadata, the list carried over
            toc |= TOC_META
            objs = [Obj(path('bench', c[0]), (code, m)) for c, m in zip(chans, counts)]
        prev = counts
        out += segment(toc, objs, interleaved(parts) if inter else contiguous(parts))
    write(dst, out)


# ---- a reader of the same rules, for real files ----

def read_tdms(fn):
    data = open(fn, 'rb').read()
    objs, order, pos, lst = {}, [], 0, []
    while pos + 28 <= len(data):
        assert data[pos:pos + 4] == b'TDSm', 'segment tag at %d' % pos
        toc = struct.unpack_from('<I', data, pos + 4)[0]
        e = '>' if toc & TOC_BIGENDIAN else '<'
        _, nxt, roff = struct.unpack_from(e + 'IQQ', data, pos + 8)
        start = pos + 28
        end = len(data) if nxt == 0xFFFFFFFFFFFFFFFF or start + nxt > len(data) else start + nxt
        if toc & TOC_META:
            p = start
            (nobj,) = struct.unpack_from(e + 'I', data, p)
            p += 4
            if toc & TOC_NEWOBJ:
                lst = []
            for _ in range(nobj):
                (ln,) = struct.unpack_from(e + 'I', data, p)
                pth = data[p + 4:p + 4 + ln].decode('utf-8', 'replace')
                p += 4 + ln
                o = objs.setdefault(pth, {'props': {}, 'index': None, 'data': [], 'now': False})
                if pth not in order:
                    order.append(pth)
                (ix,) = struct.unpack_from(e + 'I', data, p)
                p += 4
                if ix == 0xFFFFFFFF:
                    o['now'] = False
                elif ix == 0:
                    o['now'] = True
                elif ix in (0x1269, 0x126A):
                    _, _, cnt, nsc = struct.unpack_from(e + 'IIQI', data, p)
                    p += 20
                    st, bi, bo, _, _ = struct.unpack_from(e + 'IIIII', data, p + 20 * 0)
                    p += 20 * nsc
                    (nw,) = struct.unpack_from(e + 'I', data, p)
                    widths = struct.unpack_from(e + '%dI' % nw, data, p + 4)
                    p += 4 + 4 * nw
                    o['index'] = ('daqmx', st, cnt, bo, widths[bi])
                    o['now'] = True
                else:
                    ty, _, cnt = struct.unpack_from(e + 'IIQ', data, p)
                    nb = struct.unpack_from(e + 'Q', data, p + 16)[0] if ty == T_STRING else 0
                    p += ix - 4
                    o['index'] = (ty, cnt, nb)
                    o['now'] = True
                if pth not in lst:
                    lst.append(pth)
                (nprop,) = struct.unpack_from(e + 'I', data, p)
                p += 4
                for _ in range(nprop):
                    (ln,) = struct.unpack_from(e + 'I', data, p)
                    name = data[p + 4:p + 4 + ln].decode('utf-8', 'replace')
                    p += 4 + ln
                    (ty,) = struct.unpack_from(e + 'I', data, p)
                    p += 4
                    if ty == T_STRING:
                        (ln,) = struct.unpack_from(e + 'I', data, p)
                        v = data[p + 4:p + 4 + ln].decode('utf-8', 'replace')
                        p += 4 + ln
                    elif ty == T_TIME:
                        v, p = None, p + 16
                    elif ty in DTYPE:
                        v = struct.unpack_from(e + STRUCT[{0x19: T_F32, 0x1A: T_F64}.get(ty, ty)], data, p)[0]
                        p += np.dtype(DTYPE[ty]).itemsize
                    else:
                        v, p = None, p + {11: 16, 0x1B: 16, 0x08000C: 8, 0x10000D: 16}.get(ty, 0)
                    o['props'][name] = v
        if toc & TOC_RAW and end > start + roff:
            raw = data[start + roff:end]
            have = [o for o in (objs[q] for q in lst) if o['now'] and o['index'] is not None]
            if have and have[0]['index'][0] == 'daqmx':
                _, st, cnt, _, width = have[0]['index']
                chunk = cnt * width
                for c in range(len(raw) // chunk):
                    for o in have:
                        _, st, cnt, bo, width = o['index']
                        seg = np.frombuffer(raw, np.uint8, chunk, c * chunk).reshape(cnt, width)
                        dt = np.dtype(DAQMX_TYPE[st]).newbyteorder(e)
                        o['data'].append(seg[:, bo:bo + dt.itemsize].copy().view(dt).ravel())
            elif have:
                sizes = [o['index'][2] if o['index'][0] == T_STRING else
                         o['index'][1] * np.dtype(DTYPE.get(o['index'][0], 'V16')).itemsize for o in have]
                chunk = sum(sizes)
                nch = len(raw) // chunk if chunk else 0
                for c in range(nch):
                    base = c * chunk
                    if toc & TOC_INTERLEAVED:
                        dt = np.dtype([('c%d' % i, np.dtype(DTYPE[o['index'][0]]).newbyteorder(e))
                                       for i, o in enumerate(have)])
                        rec = np.frombuffer(raw, dt, have[0]['index'][1], base)
                        for i, o in enumerate(have):
                            o['data'].append(rec['c%d' % i].copy())
                    else:
                        for o, sz in zip(have, sizes):
                            if o['index'][0] in DTYPE:
                                o['data'].append(np.frombuffer(raw, np.dtype(DTYPE[o['index'][0]])
                                                               .newbyteorder(e), o['index'][1], base))
                            base += sz
        if end == len(data) and (nxt == 0xFFFFFFFFFFFFFFFF or start + nxt > len(data)):
            break
        pos = end
    out = []
    for pth in order:
        o = objs[pth]
        if pth.count("'/'") == 1 and o['data']:
            x = np.concatenate([np.asarray(d, dtype='f8') for d in o['data']])
            pr = o['props']
            out.append({'path': pth, 'count': int(len(x)),
                        'rate': 1.0 / pr['wf_increment'] if pr.get('wf_increment') else None,
                        'unit': pr.get('unit_string', ''), 'sum': float(np.sum(x)),
                        'first': [float(v) for v in x[:5]], 'min': float(np.min(x)),
                        'max': float(np.max(x))})
    return out


def main():
    if len(sys.argv) >= 3 and sys.argv[1] == 'fixtures':
        fixtures(sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else 300)
    elif len(sys.argv) >= 4 and sys.argv[1] == 'from-h5':
        rest = sys.argv[4:]
        segs = int(rest[rest.index('segments') + 1]) if 'segments' in rest else 1
        from_h5(sys.argv[2], sys.argv[3], 'interleaved' in rest, 'float32' in rest, segs)
    elif len(sys.argv) == 3 and sys.argv[1] == 'dump':
        print(json.dumps(read_tdms(sys.argv[2]), indent=1))
    else:
        sys.exit(__doc__)


if __name__ == '__main__':
    main()
