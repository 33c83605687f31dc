"""The text of numeric CSV columns, compiled: ``%.10g`` for floats, ``str`` for integers and
booleans, NaN as an empty field — the same bytes as formatting each value in Python
(``"%.10g" % x``), about 10x faster on an hour-long log (360 000 rows of some 20 columns is
7 million values: about 1 µs each in Python).

``%.10g`` (C99 §7.19.6.1, the ``g`` conversion with precision P = 10) writes a value x ≠ 0
as its 10 significant digits, correctly rounded (half to even on the exact binary value),
with X the decimal exponent of the rounded value: in fixed notation when −4 ≤ X < P, else as
d.ddddddddde±XX; trailing zeros and a trailing decimal point are removed.

The digits come from s = |x| · 10^(9−X) in double precision, one correctly rounded product
(or quotient) with an exact power of ten (10^0 … 10^22), so |s − exact| ≤ ½ ulp(s) < 10⁻⁶
for s < 10¹⁰. Rounding s to an integer then gives the correctly rounded digits unless the
fraction of s lies within :data:`HARD_MARGIN` of one half; such values, and those outside
10⁻¹² ≤ |x| < 10³¹ (the power-of-ten table), are *hard*: :func:`format_rows` leaves them
out and notes where they belong, and :func:`csv_rows` has Python format them and puts them
there. Every value is thereby written exactly as Python writes it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: |fraction of s − ½| below which a value is formatted by Python (module docstring)
HARD_MARGIN = 1e-5
#: the column kinds of :func:`format_rows`
FLOAT, INTEGER, BOOLEAN = 0, 1, 2
#: the widest field of each kind [bytes]: "-0.0000123456789", an int64, "False"
FIELD_WIDTH = {FLOAT: 16, INTEGER: 20, BOOLEAN: 5}

_POWERS_OF_TEN = np.array([10.0**k for k in range(23)])  # exact in double precision
_SMALLEST, _LARGEST = 1e-12, 1e31
_LOG10_2 = 0.3010299956639812
_PAIRS = np.frombuffer(b"".join(b"%02d" % i for i in range(100)), dtype=np.uint8)


@njit(cache=True)
def _digits(x: float) -> tuple[int, int]:
    """(q, X): the 10 significant digits of x ≠ 0 (finite) as an integer 10⁹ ≤ q < 10¹⁰
    and its decimal exponent X; q = −1 when x is hard (module docstring)."""
    a = abs(x)
    if not (_SMALLEST <= a < _LARGEST):
        return -1, 0
    # 2^(e-1) <= a < 2^e: the decimal exponent is floor((e - 1) log10 2) or one more
    exponent = int(math.floor((math.frexp(a)[1] - 1) * _LOG10_2))
    k = 9 - exponent
    s = a * _POWERS_OF_TEN[k] if k >= 0 else a / _POWERS_OF_TEN[-k]
    if s >= 1e10:
        exponent += 1
        k -= 1
        s = a * _POWERS_OF_TEN[k] if k >= 0 else a / _POWERS_OF_TEN[-k]
    whole = math.floor(s)
    fraction = s - whole  # exact: s and whole are within one of each other
    if abs(fraction - 0.5) < HARD_MARGIN:
        return -1, 0
    q = int(whole) + (1 if fraction > 0.5 else 0)
    if q >= 10_000_000_000:  # rounded up to the next power of ten
        q, exponent = 1_000_000_000, exponent + 1
    return q, exponent


@njit(cache=True)
def _put(buffer: np.ndarray, position: int, text: bytes) -> int:
    for ch in text:
        buffer[position] = ch
        position += 1
    return position


@njit(cache=True)
def _put_float(buffer: np.ndarray, position: int, x: float, digits: np.ndarray) -> int:
    """``%.10g`` of x into ``buffer`` at ``position``; returns the position after it, or
    −1 when x is hard (nothing written then). NaN is not handled here; ``digits``: scratch
    space for 10 digits. Written with few data-dependent branches: every layout writes
    its full width, then the position moves past the digits that stay (up to 16 bytes past
    the field are overwritten: the buffer needs that slack)."""
    if x == 0.0:
        buffer[position] = 45  # "-"
        position += 1 if math.copysign(1.0, x) < 0.0 else 0
        buffer[position] = 48  # "0"
        return position + 1
    if math.isinf(x):
        return _put(buffer, position, b"inf" if x > 0 else b"-inf")
    q, exponent = _digits(x)
    if q < 0:
        return -1
    significant = 10  # less the trailing zeros of q
    for power in (10, 100, 1000, 10_000, 100_000, 1_000_000, 10_000_000, 100_000_000,
                  1_000_000_000):  # fmt: skip
        significant -= 1 if q % power == 0 else 0
    for i in range(4, -1, -1):
        pair = q % 100
        q //= 100
        digits[2 * i] = _PAIRS[2 * pair]
        digits[2 * i + 1] = _PAIRS[2 * pair + 1]
    buffer[position] = 45
    position += 1 if x < 0.0 else 0
    if 0 <= exponent < 10:  # fixed notation, d…d[.d…d]
        whole = exponent + 1
        for i in range(11):
            buffer[position + i] = digits[i] if i < whole else (46 if i == whole else
                                                                 digits[i - 1])  # fmt: skip
        return position + (whole if significant <= whole else significant + 1)
    if -4 <= exponent < 0:  # 0.0…0d…d
        for i in range(6):
            buffer[position + i] = 46 if i == 1 else 48
        start = position + 1 - exponent
        for i in range(10):
            buffer[start + i] = digits[i]
        return start + significant
    buffer[position] = digits[0]  # d[.d…d]e±XX
    buffer[position + 1] = 46
    for i in range(1, 10):
        buffer[position + 1 + i] = digits[i]
    position += 1 if significant == 1 else significant + 1
    buffer[position] = 101  # "e"
    buffer[position + 1] = 45 if exponent < 0 else 43  # "-" or "+"
    magnitude = abs(exponent)  # below 100 (the range of _digits)
    buffer[position + 2] = 48 + magnitude // 10
    buffer[position + 3] = 48 + magnitude % 10
    return position + 4


@njit(cache=True)
def _put_integer(buffer: np.ndarray, position: int, value: int) -> int:
    if value == -9223372036854775807 - 1:  # its magnitude does not fit an int64
        return _put(buffer, position, b"-9223372036854775808")
    if value < 0:
        buffer[position] = 45
        position += 1
        value = -value
    digits = 1
    rest = value // 10
    while rest > 0:
        digits += 1
        rest //= 10
    for i in range(digits - 1, -1, -1):
        buffer[position + i] = 48 + value % 10
        value //= 10
    return position + digits


@njit(cache=True)
def format_rows(
    floats: np.ndarray,
    integers: np.ndarray,
    kinds: np.ndarray,
    columns: np.ndarray,
    buffer: np.ndarray,
    hard_positions: np.ndarray,
    hard_numbers: np.ndarray,
) -> tuple[int, int]:
    """The CSV rows of a table into ``buffer``, the hard floats (module docstring) left out:
    returns (bytes written, hard floats), with each hard float and the buffer position its
    text belongs at in ``hard_numbers`` and ``hard_positions`` (in the order of the text).
    Column c of the table is ``floats[:, columns[c]]`` (kinds[c] FLOAT) or
    ``integers[:, columns[c]]`` (INTEGER, BOOLEAN); ``buffer`` must hold every row at its
    widest (:data:`FIELD_WIDTH` and a separator per field), the hard arrays every float."""
    digits = np.empty(10, dtype=np.uint8)
    position = 0
    hard = 0
    rows = floats.shape[0] if floats.shape[1] > 0 else integers.shape[0]
    for i in range(rows):
        for c in range(kinds.shape[0]):
            if c > 0:
                buffer[position] = 44  # ","
                position += 1
            kind = kinds[c]
            if kind == FLOAT:
                x = floats[i, columns[c]]
                if x != x:  # NaN: an empty field
                    continue
                after = _put_float(buffer, position, x, digits)
                if after < 0:
                    hard_positions[hard] = position
                    hard_numbers[hard] = x
                    hard += 1
                else:
                    position = after
            elif kind == INTEGER:
                position = _put_integer(buffer, position, integers[i, columns[c]])
            elif integers[i, columns[c]]:
                position = _put(buffer, position, b"True")
            else:
                position = _put(buffer, position, b"False")
        buffer[position] = 10  # "\n"
        position += 1
    return position, hard


def csv_rows(
    floats: np.ndarray, integers: np.ndarray, kinds: np.ndarray, columns: np.ndarray,
    float_format: str,
) -> bytes:
    """The CSV rows of a table (:func:`format_rows`' arguments), the hard floats formatted
    by Python with ``float_format`` and put in their places."""
    width = sum(FIELD_WIDTH[int(kind)] + 1 for kind in kinds)
    rows = floats.shape[0] if floats.shape[1] > 0 else integers.shape[0]
    buffer = np.empty(rows * width + 16, dtype=np.uint8)  # 16: _put_float's slack
    hard_positions = np.empty(floats.size, dtype=np.int64)
    hard_numbers = np.empty(floats.size)
    used, hard = format_rows(floats, integers, kinds, columns, buffer, hard_positions,
                             hard_numbers)  # fmt: skip
    text = memoryview(buffer)[:used]
    pieces, start = [], 0
    for position, x in zip(hard_positions[:hard].tolist(), hard_numbers[:hard].tolist(),
                           strict=True):  # fmt: skip
        pieces += [text[start:position], (float_format % x).encode("ascii")]
        start = position
    pieces.append(text[start:])
    return b"".join(pieces)
