"""Welch power spectral density, written for slung with numpy only.

welch(x, fs) -> (f [Hz], P [unit^2/Hz]): the signal's mean removed, Hann-windowed segments
with 50 % overlap, each zero-padded to `pad` times its length, |FFT|^2 / (fs sum w^2),
one-sided (doubled except at DC and Nyquist), averaged over segments. The integral of P
over f is the signal's variance (Parseval), so a sine of amplitude A has power A^2 / 2.

peak_frequency(f, P) refines the largest bin by a parabola through it and its neighbours.
"""
import numpy as np


def welch(x, fs, nperseg=None, pad=8):
    x = np.asarray(x, dtype=float)
    x = x - np.mean(x)
    n = len(x)
    if n < 8:
        raise ValueError("welch: need at least 8 samples")
    if nperseg is None:
        nperseg = max(8, n // 2)
    nperseg = min(nperseg, n)
    step = max(1, nperseg // 2)
    window = np.hanning(nperseg)
    scale = fs * np.sum(window ** 2)
    nfft = int(pad * nperseg)
    starts = range(0, n - nperseg + 1, step)
    acc = None
    count = 0
    for s in starts:
        seg = x[s:s + nperseg]
        seg = seg - np.mean(seg)
        spec = np.abs(np.fft.rfft(seg * window, nfft)) ** 2 / scale
        acc = spec if acc is None else acc + spec
        count += 1
    P = acc / count
    # one-sided: double everything except DC and (for even nfft) Nyquist
    P[1:-1 if nfft % 2 == 0 else None] *= 2.0
    # zero padding samples the same density on a finer grid
    return np.fft.rfftfreq(nfft, 1.0 / fs), P


def peak_frequency(f, P, fmin=0.0):
    mask = f >= fmin
    idx = np.nonzero(mask)[0]
    k = idx[np.argmax(P[mask])]
    if 0 < k < len(P) - 1:
        a, b, c = P[k - 1], P[k], P[k + 1]
        denom = a - 2 * b + c
        delta = 0.5 * (a - c) / denom if denom != 0 else 0.0
        return f[k] + delta * (f[1] - f[0])
    return f[k]


def band_power(f, P, f0, f1):
    mask = (f >= f0) & (f <= f1)
    return np.trapz(P[mask], f[mask])
