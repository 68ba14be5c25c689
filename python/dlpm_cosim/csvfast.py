"""A CSV formatter for float64 tables (the master's traces).

Two implementations of one format, byte for byte the same (`tests/test_master_trace.py`):
- the Rust library `trace-csv` (`trace-csv/src/lib.rs`) through ctypes, about 1.8 us per
  63-column row (the call 1.6 us), used when it is there (`artefacts.trace_csv_library`: the
  installed package's, else the checkout's build);
- numpy in bulk (below), the fallback for a checkout where it is not built, about 6-9 us per row.

`np.savetxt(fmt="%.9g")` formats each value with Python's `%` operator: about 0.5 us per value,
33 us per row of the 64 trace columns (measured, docs in `master.py`). The numpy formatter does
the same in bulk (table look-ups of 4-digit groups, then the padding bytes squeezed out), with
the same 9 significant digits. The text differs from `%.9g` only in form (always
`d.dddddddde±XX`, trailing zeros of the mantissa dropped, `0` for zero); the values it parses
back to are those of `%.9g` (nearest 9-digit decimal; only a value within ~1e-7 of a unit of the
9th digit from a tie could round the other way).
"""
import ctypes

import numpy as np

from . import artefacts

# `trace_csv::MAX_BYTES_PER_VALUE`: `-d.dddddddde-XXX,`
_MAX_BYTES_PER_VALUE = 17


def _load():
    path = artefacts.trace_csv_library()
    if path is None:
        return None, "numpy"
    lib = ctypes.CDLL(str(path))
    f = lib.trace_csv_format_rows
    f.restype = ctypes.c_int64
    f.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_size_t]
    return f, f"rust ({path})"


_RUST, BACKEND = _load()


def format_rows(a):
    """CSV text (bytes, one line per row, comma separated, 9 significant digits) of the 2-D
    float array `a`, or None when it holds a value this formatter does not handle (non-finite,
    or magnitude outside [1e-290, 1e290]): the caller then uses `%.9g`. By the Rust library
    when it is built (`BACKEND` says which), else by numpy."""
    if _RUST is None:
        return format_rows_numpy(a)
    a = np.ascontiguousarray(a, dtype=np.float64)
    n, m = a.shape
    if n == 0:
        return b""
    cap = a.size * _MAX_BYTES_PER_VALUE
    buf = np.empty(cap, dtype=np.uint8)
    k = _RUST(a.ctypes.data, a.size, m, buf.ctypes.data, cap)
    if k == -1:
        return None
    if k < 0:
        raise ValueError(f"trace_csv_format_rows: bad arguments (shape {a.shape}, capacity {cap})")
    return buf[:k].tobytes()


def _lut4(strip):
    """Four ASCII digits of k = 0..9999 packed into a little-endian uint32 (NUL-padded when
    `strip` drops trailing zeros)."""
    out = np.zeros(10000, dtype=np.uint32)
    for k in range(10000):
        s = f"{k:04d}"
        if strip:
            s = s.rstrip("0")
        out[k] = int.from_bytes(s.encode().ljust(4, b"\0"), "little")
    return out


def _word(text):
    return int.from_bytes(text.encode("latin1").ljust(4, b"\0"), "little")


_L4S = _lut4(True)
# digits 1-4 of the mantissa: full when digits 5-8 are not all zero, else stripped too
_L4 = np.concatenate([_lut4(False), _L4S])
# sign, first digit, decimal point: index d0 + 10 * negative + 20 * (any later digit non-zero)
_L0 = np.array(
    [_word(("-" if neg else "\0") + chr(48 + d) + ("." if dot else "\0")) for dot in (0, 1) for neg in (0, 1) for d in range(10)],
    dtype=np.uint32,
)
_EMAX = 330
_E3 = np.array([_word(f"e{'-' if e < 0 else '+'}{abs(e):02d}"[:4]) for e in range(-_EMAX, _EMAX + 1)], dtype=np.uint32)
_E4 = np.array([_word(f"e{'-' if e < 0 else '+'}{abs(e):02d}"[4:] + ",") for e in range(-_EMAX, _EMAX + 1)], dtype=np.uint32)
# 10^k for k = -308..300 (correctly rounded by Python), indexed by 308 + k
_P10 = np.array([10.0**k for k in range(-308, 301)])
_ZERO = (_word("\x000"), 0, 0, 0, _word("\0,"))


def format_rows_numpy(a):
    """`format_rows` by numpy alone (the fallback, and the reference the Rust library is
    tested against)."""
    a = np.asarray(a, dtype=np.float64)
    n, m = a.shape
    if n == 0:
        return b""
    v = a.ravel()
    av = np.abs(v)
    zero = av == 0.0
    av[zero] = 1.0
    if not (np.all(av >= 1e-290) and np.all(av <= 1e290)):  # also False for NaN
        return None
    e = np.floor(np.log10(av)).astype(np.int32)
    # mantissa: the 9-digit integer nearest to |v| / 10^(e-8)
    mant = np.rint(av * _P10[308 + 8 - e])
    hi, lo = mant >= 1e9, mant < 1e8  # log10 one off near a power of ten, or rounding up
    if hi.any() or lo.any():
        e[hi] += 1
        e[lo] -= 1
        fix = hi | lo
        mant[fix] = np.rint(av[fix] * _P10[308 + 8 - e[fix]])
    q = mant.astype(np.uint32)
    d0 = q // np.uint32(100000000)
    rest = q - d0 * np.uint32(100000000)
    hi4 = rest // np.uint32(10000)
    lo4 = rest - hi4 * np.uint32(10000)
    w = np.empty((v.size, 5), dtype=np.uint32)
    w[:, 0] = _L0[d0 + 10 * (v < 0) + 20 * (rest != 0)]
    w[:, 1] = _L4[hi4 + 10000 * (lo4 == 0)]
    w[:, 2] = _L4S[lo4]
    ei = e + _EMAX
    w[:, 3] = _E3[ei]
    w[:, 4] = _E4[ei]
    if zero.any():
        w[zero] = _ZERO
    b = w.view(np.uint8).reshape(v.size, 20)
    last = b[m - 1 :: m]
    last[last == ord(",")] = ord("\n")
    return b[b != 0].tobytes()
