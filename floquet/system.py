"""Linear time-periodic second-order systems ``M x'' + C(t) x' + K(t) x = f(t)``.

:class:`PeriodicSystem` is the one input type of the package.  It stores the constant mass matrix,
the period and the coefficient matrices in one of two exact forms:

* a finite Fourier series ``K(t) = sum_j K_j exp(i j w t)``, ``w = 2 pi / period`` (from
  harmonics, from samples by FFT, from a function by FFT of its samples), or
* piecewise-constant pieces ``(K_i, C_i, duration_i)`` (:meth:`PeriodicSystem.piecewise`), whose
  Fourier coefficients are evaluated analytically for any harmonic on request.

Units are free but must be consistent; with SI input the exponents are in rad/s.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from floquet.errors import PeriodError, ShapeError

__all__ = ["PeriodicSystem", "Piece"]

#: Harmonics whose norm is below this fraction of the largest one are dropped after an FFT.
_FFT_DROP = 1e-15


def _square(a, name: str, n: int | None = None, dtype=float) -> np.ndarray:
    try:
        arr = np.array(a, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ShapeError(name, f"not a numeric array ({exc})") from None
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        want = f"({n}, {n})" if n else "(n, n)"
        raise ShapeError(name, f"expected a square matrix of shape {want}, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ShapeError(name, f"expected shape ({n}, {n}) to match M, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(name, "contains NaN or inf")
    arr.setflags(write=False)
    return arr


def _period(period, name: str = "period") -> float:
    try:
        p = float(period)
    except (TypeError, ValueError):
        raise PeriodError(name, f"expected a positive number, got {period!r}") from None
    if not np.isfinite(p) or p <= 0.0:
        raise PeriodError(name, f"expected a positive finite number, got {period!r}")
    return p


def _mass(M) -> np.ndarray:
    M = _square(M, "M")
    if M.shape[0] == 0:
        raise ShapeError("M", "empty matrix")
    if not np.allclose(M, M.T, rtol=1e-10, atol=1e-14 * np.abs(M).max()):
        raise ShapeError("M", "mass matrix must be symmetric")
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise ShapeError("M", "mass matrix must be positive definite") from None
    return M


def freeze_harmonics(h: Mapping[int, np.ndarray]) -> Mapping[int, np.ndarray]:
    """A read-only mapping ``{j: (n, n) array}`` of harmonics sorted by their index ``j``."""
    return MappingProxyType(dict(sorted(h.items())))


def _harmonics_dict(H, name: str, n: int) -> dict[int, np.ndarray]:
    """Validate ``{j: (n, n)}`` and complete/check the Hermitian symmetry of a real K(t)."""
    if not isinstance(H, Mapping) or len(H) == 0:
        raise ShapeError(name, "expected a non-empty dict {j: (n, n) array}")
    out: dict[int, np.ndarray] = {}
    for key, val in H.items():
        if isinstance(key, bool) or not isinstance(key, int | np.integer):
            raise ShapeError(name, f"harmonic index {key!r} is not an integer")
        out[int(key)] = np.array(_square(val, f"{name}[{key}]", n, complex))
    has_negative = any(j < 0 for j in out)
    if not has_negative:
        # only j >= 0 given: complete by K_{-j} = conj(K_j) (real K(t))
        for j in [j for j in out if j > 0]:
            out[-j] = out[j].conj()
    else:
        for j in list(out):
            partner = out.get(-j)
            scale = max(np.abs(out[j]).max(), 1e-300)
            if partner is None:
                if np.abs(out[j]).max() == 0.0:
                    out[-j] = out[j].copy()
                    continue
                raise ShapeError(name, f"harmonic {-j} missing: give all of +-j or only j >= 0")
            if np.abs(partner - out[j].conj()).max() > 1e-10 * scale:
                raise ShapeError(
                    name, f"harmonics {j} and {-j} are not complex conjugate: K(t) must be real"
                )
    scale0 = max(np.abs(v).max() for v in out.values())
    if np.abs(out.get(0, np.zeros((n, n)))).max() > 0 or scale0 > 0:
        if 0 in out and np.abs(out[0].imag).max() > 1e-10 * max(scale0, 1e-300):
            raise ShapeError(name, "harmonic 0 must be real")
    for v in out.values():
        v.setflags(write=False)
    return out


def _fft_harmonics(samples: np.ndarray) -> dict[int, np.ndarray]:
    """Fourier coefficients of the trigonometric interpolant of equally spaced samples.

    ``samples`` has shape ``(N, n, n)`` at ``t_k = k T / N``; the Nyquist term of an even ``N``
    is split evenly between ``+-N/2`` so that the interpolant stays real.
    """
    N = samples.shape[0]
    X = np.fft.fft(samples, axis=0) / N
    out: dict[int, np.ndarray] = {}
    for j in range(-(N // 2), N // 2 + 1):
        c = X[j % N].copy()
        if N % 2 == 0 and abs(j) == N // 2:
            c = c / 2.0
        out[j] = c
    out[0] = out[0].real.astype(complex)
    biggest = max(np.abs(v).max() for v in out.values())
    keep = {j: v for j, v in out.items() if j == 0 or np.abs(v).max() > _FFT_DROP * biggest}
    for v in keep.values():
        v.setflags(write=False)
    return keep


@dataclass(frozen=True, eq=False)
class Piece:
    """One constant interval of a piecewise-constant system.

    Attributes
    ----------
    K, C : ndarray, shape (n, n)
        Stiffness and damping on the interval.
    duration : float
        Length of the interval (s).
    """

    K: np.ndarray
    C: np.ndarray
    duration: float


@dataclass(frozen=True, eq=False)
class PeriodicSystem:
    """``M x'' + C(t) x' + K(t) x = f(t)`` with ``K`` and ``C`` periodic of period ``period``.

    Build it with one of the constructors :meth:`from_harmonics`, :meth:`from_samples`,
    :meth:`from_function` or :meth:`piecewise`; the fields are read-only.

    Attributes
    ----------
    M : ndarray, shape (n, n)
        Constant symmetric positive definite mass matrix.
    period : float
        Period ``T`` of the coefficients (s).
    K_harmonics, C_harmonics : mapping int -> complex ndarray (n, n)
        Fourier coefficients ``K(t) = sum_j K_j exp(i j w t)`` with ``K_{-j} = conj(K_j)``.
        For a piecewise system these hold only harmonic 0 (the mean); use :meth:`K_harmonic`
        for any harmonic (analytic coefficients of the pieces).
    pieces : tuple of Piece or None
        The exact pieces of a piecewise-constant system.
    K_function, C_function : callable or None
        ``t -> (n, n)``: the exact coefficient of :meth:`from_function`, used by integration.
    forcing : None, ndarray (n,), ndarray (m, n) or callable
        Optional default forcing for :func:`floquet.floquet_response`: constant, one constant
        vector per piece, or ``f(t) -> (n,)``.
    source : str
        ``"harmonics"``, ``"samples"``, ``"function"`` or ``"piecewise"``.
    """

    M: np.ndarray
    period: float
    K_harmonics: Mapping[int, np.ndarray] = field(repr=False)
    C_harmonics: Mapping[int, np.ndarray] = field(repr=False)
    pieces: tuple[Piece, ...] | None = field(default=None, repr=False)
    K_function: Callable[[float], np.ndarray] | None = field(default=None, repr=False)
    C_function: Callable[[float], np.ndarray] | None = field(default=None, repr=False)
    forcing: object = field(default=None, repr=False)
    source: str = "harmonics"

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_harmonics(cls, M, C, K_harmonics, period, *, forcing=None) -> PeriodicSystem:
        """System from Fourier coefficients.

        Parameters
        ----------
        M : array_like, shape (n, n)
            Mass matrix.
        C : array_like (n, n) or dict {int: array_like (n, n)}
            Constant damping or its harmonics (same convention as ``K_harmonics``).
        K_harmonics : dict {int: array_like (n, n)}
            ``K(t) = sum_j K_j exp(i j w t)``, ``w = 2 pi / period``.  Either all of ``+-j``
            (checked to be complex conjugate: K(t) real) or only ``j >= 0`` (the negative ones
            are completed as conjugates).
        period : float
            Period (s).
        forcing : optional
            Default forcing for the response (see class doc).
        """
        M = _mass(M)
        n = M.shape[0]
        T = _period(period)
        Kh = _harmonics_dict(K_harmonics, "K_harmonics", n)
        if isinstance(C, Mapping):
            Ch = _harmonics_dict(C, "C_harmonics", n)
        else:
            Ch = {0: np.array(_square(C, "C", n), dtype=complex)}
        return cls(
            M=M,
            period=T,
            K_harmonics=freeze_harmonics(Kh),
            C_harmonics=freeze_harmonics(Ch),
            forcing=check_forcing(forcing, n, None),
            source="harmonics",
        )

    @classmethod
    def from_samples(cls, M, C, K_samples, period, *, forcing=None) -> PeriodicSystem:
        """System from samples equally spaced over one period.

        Parameters
        ----------
        M : array_like, shape (n, n)
        C : array_like, shape (n, n) or (n_c, n, n)
            Constant damping or its samples at ``t_k = k T / n_c`` (k = 0 .. n_c-1).
        K_samples : array_like, shape (n_samples, n, n)
            ``K(t_k)`` at ``t_k = k T / n_samples``, k = 0 .. n_samples-1 (t = T excluded).
        period : float

        Notes
        -----
        The harmonics are those of the trigonometric interpolant (FFT); a non-smooth K(t)
        aliases, so use :meth:`piecewise` or :meth:`from_harmonics` when the exact series is
        known.
        """
        M = _mass(M)
        n = M.shape[0]
        T = _period(period)
        Ks = _samples(K_samples, "K_samples", n)
        C_arr = np.asarray(C, dtype=float) if not callable(C) else None
        if C_arr is not None and C_arr.ndim == 3:
            Ch = _fft_harmonics(_samples(C_arr, "C_samples", n))
        else:
            Ch = {0: np.array(_square(C, "C", n), dtype=complex)}
        return cls(
            M=M,
            period=T,
            K_harmonics=freeze_harmonics(_fft_harmonics(Ks)),
            C_harmonics=freeze_harmonics(Ch),
            forcing=check_forcing(forcing, n, None),
            source="samples",
        )

    @classmethod
    def from_function(cls, M, C, K_of_t, period, n_samples=64, *, forcing=None) -> PeriodicSystem:
        """System from a callable stiffness ``K_of_t(t) -> (n, n)``.

        The callable is kept (exact coefficient for :func:`floquet.monodromy` integration) and
        sampled at ``n_samples`` points for the harmonics used by :func:`floquet.hill`.

        Parameters
        ----------
        M : array_like, shape (n, n)
        C : array_like (n, n) or callable ``t -> (n, n)``
        K_of_t : callable
            ``t -> (n, n)`` periodic with ``period``.
        period : float
        n_samples : int
            FFT samples per period (>= 1); harmonics up to ``n_samples // 2``.
        """
        M = _mass(M)
        n = M.shape[0]
        T = _period(period)
        if not callable(K_of_t):
            raise ShapeError("K_of_t", "expected a callable t -> (n, n)")
        if isinstance(n_samples, bool) or not isinstance(n_samples, int | np.integer):
            raise ShapeError("n_samples", f"expected an integer >= 1, got {n_samples!r}")
        if n_samples < 1:
            raise ShapeError("n_samples", f"expected an integer >= 1, got {n_samples}")
        t = np.arange(n_samples) * T / n_samples
        Ks = np.array([_square(K_of_t(tk), "K_of_t(t)", n) for tk in t])
        if callable(C):
            Cs = np.array([_square(C(tk), "C_of_t(t)", n) for tk in t])
            Ch = _fft_harmonics(Cs)
            C_fun = C
        else:
            Ch = {0: np.array(_square(C, "C", n), dtype=complex)}
            C_fun = None
        return cls(
            M=M,
            period=T,
            K_harmonics=freeze_harmonics(_fft_harmonics(Ks)),
            C_harmonics=freeze_harmonics(Ch),
            K_function=K_of_t,
            C_function=C_fun,
            forcing=check_forcing(forcing, n, None),
            source="function",
        )

    @classmethod
    def piecewise(cls, M, C, K_pieces, durations, *, forcing=None) -> PeriodicSystem:
        """Piecewise-constant system; ``period = sum(durations)``.

        Parameters
        ----------
        M : array_like, shape (n, n)
        C : array_like (n, n) or sequence of m arrays (n, n)
            Constant damping, or one damping matrix per piece.
        K_pieces : sequence of m arrays (n, n)
            ``K(t) = K_i`` for ``t_{i-1} <= t < t_i`` (t_0 = 0, t_i = d_1 + ... + d_i).
        durations : sequence of m positive floats
            Durations ``d_i`` (s).
        forcing : None, array (n,), array (m, n) or callable, optional
            Default forcing for :func:`floquet.floquet_response`.
        """
        M = _mass(M)
        n = M.shape[0]
        if isinstance(K_pieces, np.ndarray) and K_pieces.ndim == 3:
            K_pieces = list(K_pieces)
        if not isinstance(K_pieces, Sequence) or len(K_pieces) == 0:
            raise ShapeError("K_pieces", "expected a non-empty sequence of (n, n) arrays")
        Ks = [_square(K, f"K_pieces[{i}]", n) for i, K in enumerate(K_pieces)]
        m = len(Ks)
        try:
            d = np.atleast_1d(np.asarray(durations, dtype=float))
        except (TypeError, ValueError):
            raise PeriodError(
                "durations", f"expected positive numbers, got {durations!r}"
            ) from None
        if d.shape != (m,):
            raise ShapeError("durations", f"expected {m} durations (one per piece), got {d.shape}")
        for i, di in enumerate(d):
            _period(di, f"durations[{i}]")
        try:
            C_arr = np.asarray(C, dtype=float)
        except (TypeError, ValueError):
            raise ShapeError(
                "C", "expected an (n, n) array or one (n, n) array per piece"
            ) from None
        if C_arr.ndim == 3:
            if C_arr.shape[0] != m:
                raise ShapeError(
                    "C", f"expected one damping matrix per piece ({m}), got {C_arr.shape[0]}"
                )
            Cs = [_square(Ci, f"C[{i}]", n) for i, Ci in enumerate(C_arr)]
        else:
            Cs = [_square(C_arr, "C", n)] * m
        pieces = tuple(Piece(K, Ci, float(di)) for K, Ci, di in zip(Ks, Cs, d, strict=True))
        T = float(d.sum())
        K0 = sum(p.K * p.duration for p in pieces) / T
        C0 = sum(p.C * p.duration for p in pieces) / T
        K0 = np.array(K0, dtype=complex)
        C0 = np.array(C0, dtype=complex)
        K0.setflags(write=False)
        C0.setflags(write=False)
        return cls(
            M=M,
            period=T,
            K_harmonics=freeze_harmonics({0: K0}),
            C_harmonics=freeze_harmonics({0: C0}),
            pieces=pieces,
            forcing=check_forcing(forcing, n, m),
            source="piecewise",
        )

    # ------------------------------------------------------------------ display
    def __repr__(self) -> str:
        h = "piecewise" if self.is_piecewise else f"harmonics <= {self.max_harmonic}"
        forced = ", forced" if self.forcing is not None else ""
        return (f"<PeriodicSystem n={self.n}, period={self.period:.6g} s "
                f"({self.fundamental_hz:.6g} Hz), {h}, from {self.source}{forced}>")

    def _repr_html_(self) -> str:
        import html

        return f"<code>{html.escape(repr(self))}</code>"

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return self.M.shape[0]

    @property
    def omega(self) -> float:
        """Fundamental circular frequency ``w = 2 pi / period`` (rad/s)."""
        return 2.0 * np.pi / self.period

    @property
    def fundamental_hz(self) -> float:
        """Fundamental frequency ``1 / period`` (Hz)."""
        return 1.0 / self.period

    @property
    def is_piecewise(self) -> bool:
        """True for a piecewise-constant system (exact pieces kept)."""
        return self.pieces is not None

    @property
    def max_harmonic(self) -> int | None:
        """Highest harmonic index present, or None for piecewise systems (infinite series)."""
        if self.is_piecewise:
            return None
        return max(max(self.K_harmonics), max(self.C_harmonics))

    @property
    def breakpoints(self) -> np.ndarray:
        """Piece boundaries ``[0, t_1, ..., t_m = T]`` (piecewise systems only), shape (m+1,)."""
        if not self.is_piecewise:
            raise ValueError("breakpoints: only piecewise systems have pieces")
        return np.concatenate([[0.0], np.cumsum([p.duration for p in self.pieces])])

    # ------------------------------------------------------------------ coefficients
    def _piece_harmonic(self, j: int, attr: str) -> np.ndarray:
        tb = self.breakpoints
        w = self.omega
        T = self.period
        out = np.zeros((self.n, self.n), dtype=complex)
        for p, a, b in zip(self.pieces, tb[:-1], tb[1:], strict=True):
            if j == 0:
                f = (b - a) / T
            else:
                f = (np.exp(-1j * j * w * a) - np.exp(-1j * j * w * b)) / (1j * j * w * T)
            out += f * getattr(p, attr)
        return out

    def K_harmonic(self, j: int) -> np.ndarray:
        """Fourier coefficient ``K_j``, complex (n, n); zero when absent (exact for pieces)."""
        if self.is_piecewise:
            return self._piece_harmonic(int(j), "K")
        v = self.K_harmonics.get(int(j))
        return np.zeros((self.n, self.n), complex) if v is None else np.array(v)

    def C_harmonic(self, j: int) -> np.ndarray:
        """Fourier coefficient ``C_j``, complex (n, n); zero when absent (exact for pieces)."""
        if self.is_piecewise:
            return self._piece_harmonic(int(j), "C")
        v = self.C_harmonics.get(int(j))
        return np.zeros((self.n, self.n), complex) if v is None else np.array(v)

    def harmonic_indices(self, H: int) -> list[int]:
        """Harmonic indices ``|j| <= H`` with a possibly nonzero K_j or C_j."""
        if self.is_piecewise:
            return list(range(-H, H + 1))
        idx = set(self.K_harmonics) | set(self.C_harmonics)
        return sorted(j for j in idx if abs(j) <= H)

    def K_at(self, t) -> np.ndarray:
        """Stiffness at time ``t`` (s), real (n, n)."""
        return self._evaluate(t, "K")

    def C_at(self, t) -> np.ndarray:
        """Damping at time ``t`` (s), real (n, n)."""
        return self._evaluate(t, "C")

    def _evaluate(self, t, which: str) -> np.ndarray:
        t = float(t)
        if self.is_piecewise:
            s = t % self.period
            i = int(np.searchsorted(self.breakpoints[1:], s, side="right"))
            i = min(i, len(self.pieces) - 1)
            return np.array(getattr(self.pieces[i], which))
        fun = self.K_function if which == "K" else self.C_function
        if fun is not None:
            return np.asarray(fun(t), dtype=float)
        harm = self.K_harmonics if which == "K" else self.C_harmonics
        w = self.omega
        out = np.zeros((self.n, self.n), dtype=complex)
        for j, v in harm.items():
            out += v * np.exp(1j * j * w * t)
        return out.real

    def state_matrix(self, t) -> np.ndarray:
        """First-order matrix ``A(t) = [[0, I], [-M^-1 K(t), -M^-1 C(t)]]``, shape (2n, 2n)."""
        n = self.n
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -np.linalg.solve(self.M, self.K_at(t))
        A[n:, n:] = -np.linalg.solve(self.M, self.C_at(t))
        return A

    def mean(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Time-averaged system ``(M, C_0, K_0)``, real (n, n) each."""
        return self.M, self.C_harmonic(0).real, self.K_harmonic(0).real

    # ------------------------------------------------------------------ transformations
    def with_period(self, period) -> PeriodicSystem:
        """Same coefficients in phase, new period (e.g. another speed of a gearbox).

        The harmonics ``K_j`` stay; piece durations scale with the period.  A ``K_function``
        is rescaled in time, ``K_new(t) = K_old(t * T_old / T_new)``.
        """
        T = _period(period)
        r = self.period / T
        kw: dict = {"period": T}
        if self.pieces is not None:
            kw["pieces"] = tuple(Piece(p.K, p.C, p.duration / r) for p in self.pieces)
        if self.K_function is not None:
            f = self.K_function
            kw["K_function"] = lambda t, _f=f, _r=r: _f(t * _r)
        if self.C_function is not None:
            g = self.C_function
            kw["C_function"] = lambda t, _g=g, _r=r: _g(t * _r)
        return replace(self, **kw)

    def project(self, E) -> PeriodicSystem:
        """Galerkin projection ``x = E z``: ``E^T M E z'' + E^T C E z' + E^T K E z``.

        Parameters
        ----------
        E : array_like, shape (n, r)

        Returns
        -------
        PeriodicSystem
            With ``r`` DOF; forcing (if any) is projected too.
        """
        E = np.asarray(E, dtype=float)
        if E.ndim != 2 or E.shape[0] != self.n:
            raise ShapeError("E", f"expected shape ({self.n}, r), got {E.shape}")

        def pr(a):
            out = E.T @ a @ E
            out.setflags(write=False)
            return out

        kw: dict = {"M": pr(self.M)}
        kw["K_harmonics"] = freeze_harmonics({j: pr(v) for j, v in self.K_harmonics.items()})
        kw["C_harmonics"] = freeze_harmonics({j: pr(v) for j, v in self.C_harmonics.items()})
        if self.pieces is not None:
            kw["pieces"] = tuple(Piece(pr(p.K), pr(p.C), p.duration) for p in self.pieces)
        if self.K_function is not None:
            f = self.K_function
            kw["K_function"] = lambda t, _f=f: E.T @ np.asarray(_f(t), float) @ E
        if self.C_function is not None:
            g = self.C_function
            kw["C_function"] = lambda t, _g=g: E.T @ np.asarray(_g(t), float) @ E
        fo = self.forcing
        if fo is not None:
            if callable(fo):
                kw["forcing"] = lambda t, _f=fo: E.T @ np.asarray(_f(t), float)
            else:
                kw["forcing"] = np.asarray(fo) @ E
        return replace(self, **kw)


def _samples(S, name: str, n: int) -> np.ndarray:
    try:
        arr = np.array(S, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapeError(name, f"not a numeric array ({exc})") from None
    if arr.ndim != 3 or arr.shape[1:] != (n, n) or arr.shape[0] < 1:
        raise ShapeError(name, f"expected shape (n_samples, {n}, {n}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ShapeError(name, "contains NaN or inf")
    return arr


def check_forcing(forcing, n: int, m: int | None):
    """``forcing`` checked: None, a callable ``f(t)``, or a read-only array of shape (n,) (or
    (m, n): one per piece of a piecewise system with ``m`` pieces); raises
    :class:`~floquet.errors.ShapeError` otherwise."""
    if forcing is None or callable(forcing):
        return forcing
    f = np.array(forcing, dtype=float)
    if f.shape == (n,):
        f.setflags(write=False)
        return f
    if m is not None and f.shape == (m, n):
        f.setflags(write=False)
        return f
    want = f"({n},)" + (f" or ({m}, {n})" if m is not None else "")
    raise ShapeError("forcing", f"expected shape {want} or a callable f(t), got {f.shape}")
