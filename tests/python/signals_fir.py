"""scipy references for the streaming preprocessing (tests/tests/signals_preprocess.rs).

usage: signals_fir.py band IN.f64 FS LO HI EDGE DB TAPS_OUT.f64 Y_OUT.f64
       signals_fir.py poly IN.f64 UP DOWN Y_OUT.f64

band: kaiserord(DB, EDGE/nyq) taps (made odd), firwin with cutoffs LO-EDGE/2 and HI+EDGE/2
(low-/high-pass when one falls outside (0, nyq)), applied zero-phase as a direct convolution of the
symmetric-padded record (numpy pad mode "symmetric", M = (taps-1)/2 each side).
poly: scipy.signal.resample_poly(x, UP, DOWN) with its defaults.
"""
import sys

import numpy as np
from scipy.signal import firwin, kaiserord, resample_poly

a = sys.argv[1:]
if a[0] == "band":
    x = np.fromfile(a[1], dtype="<f8")
    fs, lo, hi, edge, db = map(float, a[2:7])
    nyq = fs / 2
    numtaps, beta = kaiserord(db, edge / nyq)
    if numtaps % 2 == 0:
        numtaps += 1
    f1, f2 = lo - edge / 2, hi + edge / 2
    win = ("kaiser", beta)
    if f1 <= 0:
        h = firwin(numtaps, f2, window=win, fs=fs)
    elif f2 >= nyq:
        h = firwin(numtaps, f1, window=win, pass_zero=False, fs=fs)
    else:
        h = firwin(numtaps, [f1, f2], window=win, pass_zero=False, fs=fs)
    m = (numtaps - 1) // 2
    y = np.convolve(np.pad(x, m, mode="symmetric"), h, mode="valid")
    h.astype("<f8").tofile(a[7])
    y.astype("<f8").tofile(a[8])
elif a[0] == "poly":
    x = np.fromfile(a[1], dtype="<f8")
    resample_poly(x, int(a[2]), int(a[3])).astype("<f8").tofile(a[4])
else:
    sys.exit(f"unknown mode {a[0]}")
