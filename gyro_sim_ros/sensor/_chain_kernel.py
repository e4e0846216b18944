"""The numba path of a ``SensorChain`` sub-step: one ``kernels.chain_substep`` call.

:class:`ChainKernel` builds the kernels' arenas (``_kernel_layout.py``) from the chain's
constants and state, rebinds the chain's state arrays to views of them (the kernels then
update them in place), keeps the scratch arrays the kernels write their raw samples, draws
and ODR rows to, and runs the engine steps the compiled closed form does not cover (springs,
a step the closed form rejects) through the numpy engine between two kernel calls. The
triad's kernel path (``_triad_kernel.py``) runs ``kernels.triad_substep`` through the same
:meth:`ChainKernel.step`.

The kernels module (and numba) is imported on the first sub-step, not with the package.
"""

from __future__ import annotations

import ctypes

import numpy as np

from gyro_sim_ros.physics.backend import kernel_module
from gyro_sim_ros.physics.propagation import REGULAR_THRESHOLD
from gyro_sim_ros.sensor._kernel_layout import (
    L_BITGEN,
    L_BLOCK_INDEX,
    L_RUN,
    N_BITGEN,
    N_LAYOUT,
    N_PARAMS,
    P_AGC_KI,
    P_AGC_KP,
    P_CLOSED,
    P_FORCE_NOMINAL,
    P_FS2,
    P_FS3,
    P_LENGTH,
    P_LSB2,
    P_LSB3,
    P_N_COEFFS,
    P_ODR_PERIOD,
    P_OMEGA_NOMINAL,
    P_ORIGIN,
    P_PLL_KI,
    P_PLL_KP,
    P_PSD2,
    P_PSD3,
    P_PULL,
    P_QUANTISE,
    P_RAW_RATE,
    P_READY_COUNT,
    P_REGULAR,
    P_SETPOINT,
    P_SIGMA,
    P_SPACING,
    P_THERMAL,
    P_TOL_A,
    P_TOL_P,
    P_U_MAX,
    P_UNDAMPED,
    R_K_MASK,
    R_K_SHIFT,
    R_ODR_SHIFT,
    S_CAPACITY,
    S_ENGINE,
    S_MASK,
    S_NOT_DONE,
)

KERNELS_MODULE = "gyro_sim_ros.sensor.kernels"
_NO_TIPS = np.zeros((0, 0, 2))                       # kernel arguments of sub-steps without a numpy engine step
_NO_CARRIER = np.zeros((0, 0), dtype=complex)


def arena(parts: dict, dtype) -> tuple[np.ndarray, dict, dict]:
    """Copy ``parts`` (name -> array) into one flat array.

    Returns (the array, name -> view of it in the part's shape, name -> offset).
    """
    sizes = [np.size(part) for part in parts.values()]
    offsets = np.cumsum([0] + sizes)
    flat = np.empty(int(offsets[-1]), dtype=dtype)
    views, starts = {}, {}
    for (name, part), start, stop in zip(parts.items(), offsets[:-1], offsets[1:], strict=True):
        view = flat[start:stop].reshape(np.shape(part))
        view[...] = part
        views[name] = view
        starts[name] = int(start)
    return flat, views, starts


def pcg64_words_address(bit_generator) -> int:
    """Return the address of numpy's PCG64 state words (state, increment: 2 x 2 uint64), or 0.

    0 for anything but a ``np.random.PCG64`` (PCG64DXSM, MT19937, a subclass, ...) and when the
    words at that address are not the state the bit generator reports (its ``pcg64_random_t``
    as numpy's native ``__uint128_t``, low word first: x86-64 with gcc or clang; a build with
    numpy's emulated 128-bit arithmetic stores the high word first). The kernels then step it
    in registers (``_normal_kernel.py``).
    """
    if type(bit_generator) is not np.random.PCG64:
        return 0
    # numpy's pcg64_state: {pcg64_random_t *pcg_state; int has_uint32; uint32_t uinteger}
    address = ctypes.c_void_p.from_address(bit_generator.ctypes.state_address).value or 0
    if not address:
        return 0
    words = tuple((ctypes.c_uint64 * 4).from_address(address))
    state = bit_generator.state["state"]
    expected = tuple(int(value) >> shift & 0xffffffffffffffff
                     for value in (state["state"], state["inc"]) for shift in (0, 64))
    return address if words == expected else 0


def bit_generator_pointers(rng: np.random.Generator | None) -> np.ndarray:
    """Return the addresses [next_uint64, next_double, state, PCG64 words] of a Generator's bit generator.

    uint64 (N_BITGEN,), from the ctypes interface numpy exposes (entries G_* of
    ``_kernel_layout``): through them the kernels draw what ``rng.standard_normal`` would. The
    last is :func:`pcg64_words_address` (0: the kernels call the first two). Zeros (the kernels
    then take numpy's draws) for anything but a plain Generator.
    """
    if type(rng) is not np.random.Generator:
        return np.zeros(N_BITGEN, dtype=np.uint64)
    bit_generator = rng.bit_generator
    interface = bit_generator.ctypes
    return np.array([ctypes.cast(interface.next_uint64, ctypes.c_void_p).value,
                     ctypes.cast(interface.next_double, ctypes.c_void_p).value,
                     interface.state_address, pcg64_words_address(bit_generator)], dtype=np.uint64)


class ChainKernel:
    """The numba sub-step of ``chain``, a ``SensorChain`` (module docstring).

    Its state arrays are the chain's (``chain.py`` imports this module: the chain is not
    annotated here, which would make an import cycle).

    Attributes
    ----------
    kernels : module or None
        ``gyro_sim_ros.sensor.kernels``, imported on the first sub-step.
    fused : tuple or None
        (arenas (F, C, I, flags), closed form in the kernel, the bank's states array, the noise
        Generator, draws in the kernel): made on the first sub-step and again when the bank's
        states or the chain's ``rng`` were replaced.
    numpy_draws : bool
        The sub-step's draws are made by numpy before the kernel (no bit-generator pointers, or
        every engine step in numpy).
    raw_scratch : ndarray
        Where the kernels write each sub-step's raw times (K,) then measured tips (B, K, 2).
    max_instants : int
        ODR instants a sub-step (<= one loop period) can hold.
    """

    def __init__(self, chain) -> None:
        self.chain = chain
        self.kernels = None
        self.fused = None
        self.numpy_draws = False
        self.raw_scratch = None
        self.draw_scratch = None
        self.row_scratch = None
        self.max_instants = 0
        self._operator = None                # the engine's one-entry operator cache (packed, key, info)

    def __getstate__(self) -> dict:
        """Pickle / deepcopy without the arenas and the module, with a copy of the operator cache.

        The arenas hold the address of the chain's Generator state: the copy makes its own on
        its first sub-step. The operator cache (packed, key, info) goes with it, so that the
        copy reuses or warm-starts (``physics.kernels.closed_form_into``) from the same operator
        as the original: it runs on bit for bit.
        """
        operator = None if self._operator is None else tuple(np.array(a) for a in self._operator)
        return {"chain": self.chain, "operator": operator}

    def __setstate__(self, state: dict) -> None:
        self.__init__(state["chain"])
        self._operator = state.get("operator")

    # ------------------------------------------------------------------ set-up
    def setup(self) -> tuple:
        """Return :attr:`fused`, (re)built when needed.

        The chain's state arrays are rebound to views of the arenas (the values carried over),
        which the kernels then update in place.
        """
        fused = self.fused
        chain = self.chain
        bank = chain.bank
        if fused is not None and fused[2] is bank.states and fused[3] is chain.rng:
            return fused
        if self.kernels is None:
            self.kernels = kernel_module(KERNELS_MODULE, chain.backend)
        b = chain.count
        linear = bank.form.linear
        # the engine step in the kernel when the closed form can serve the bank
        closed = bank.fused_kernel_ready
        params = self._params()
        if closed:
            blocks, scales = linear.blocks, linear.scales
        else:                                      # placeholders: every engine step takes the numpy code
            blocks, scales = np.zeros((1, 4), dtype=np.int64), np.ones(1)
        size = linear.size
        if self._operator is None:
            packed = np.zeros((b, 2 * size + 4, size // 2), dtype=complex)
            key, info = np.zeros((b, 8)), np.zeros(2)
        else:
            packed, key, info = self._operator
        # the noise Generator drawn from in the kernels (kept alive by chain.rng)
        bitgen = bit_generator_pointers(chain.rng).astype(np.int64)
        self.numpy_draws = chain.rng is not None and (not bitgen[0] or not closed)
        floats = {"params": params, "matrix": linear.matrix, "scales": scales, "tip": linear.tip_output,
                  "sos_sense": chain.sos_sense, "sos_drive": chain.sos_drive, "key": key, "info": info,
                  "states": bank.states, "drive": chain.drive_state, "zi_sense": chain.zi_sense,
                  "zi_drive": chain.zi_drive}
        complexes = {"packed": packed, "z_state": chain.z_state}
        layout = np.zeros(N_LAYOUT, dtype=np.int64)
        ints = {"layout": layout, "blocks": blocks, "run": chain.ready_runs, "bitgen": bitgen}
        arena_f, views_f, at_f = arena(floats, float)
        arena_c, views_c, at_c = arena(complexes, complex)
        layout[:] = [b, linear.matrix.shape[1], scales.shape[0], size, chain.sos_sense.shape[0],
                     chain.sos_drive.shape[0], at_f["params"], at_f["matrix"], at_f["scales"], at_f["tip"],
                     at_f["sos_sense"], at_f["sos_drive"], at_f["key"], at_f["info"], at_f["states"],
                     at_f["drive"], at_f["zi_sense"], at_f["zi_drive"], at_c["packed"], at_c["z_state"],
                     0, 0, 0]
        sizes = np.cumsum([0] + [np.size(v) for v in ints.values()])
        layout[L_BLOCK_INDEX], layout[L_RUN], layout[L_BITGEN] = sizes[1:4]
        arena_i, views_i, _ = arena(ints, np.int64)
        # rebind the state to the arenas (the kernels step it in place from now on)
        bank.states = views_f["states"]
        chain.drive_state = views_f["drive"]
        chain.zi_sense = views_f["zi_sense"]
        chain.zi_drive = views_f["zi_drive"]
        chain.z_state = views_c["z_state"]
        chain.ready_runs = views_i["run"]
        chain.flags = np.ascontiguousarray(chain.flags)
        self._operator = (views_c["packed"], views_f["key"], views_f["info"])
        fused = self.fused = ((arena_f, arena_c, arena_i, chain.flags), closed, bank.states, chain.rng,
                              closed and not self.numpy_draws)
        if self.raw_scratch is None:
            self.raw_scratch = np.empty(0)
            self._grow_scratch(0)
            self.max_instants = rows = int(chain.config.drive.loop_period_s / chain.odr_period_s) + 2
            self.row_scratch = (np.empty(rows), np.empty((rows, 3, b)), np.empty((rows, b), dtype=complex),
                                np.empty((rows, 2, b), dtype=bool))
        return fused

    def _params(self) -> np.ndarray:
        """Return the chain's scalar parameters (N_PARAMS,) for the kernels (P_* entries)."""
        chain = self.chain
        drv = chain.config.drive
        gains = chain.gains
        form = chain.bank.form
        lsb = (1.0, 1.0) if chain.adc_lsb is None else tuple(float(v) for v in chain.adc_lsb)
        values = {
            P_SIGMA: chain.pickoff_sigma, P_FS2: chain.adc_full_scale[0], P_FS3: chain.adc_full_scale[1],
            P_LSB2: lsb[0], P_LSB3: lsb[1], P_QUANTISE: float(chain.adc_lsb is not None), P_LENGTH: chain.length_m,
            P_ORIGIN: chain.origin_s, P_SPACING: chain.raw_spacing_s, P_ODR_PERIOD: chain.odr_period_s,
            P_CLOSED: float(chain.closed_loop), P_SETPOINT: drv.amplitude_setpoint_m, P_AGC_KI: gains.agc_ki,
            P_AGC_KP: gains.agc_kp, P_PLL_KI: gains.pll_ki, P_PLL_KP: gains.pll_kp, P_U_MAX: drv.max_force_factor,
            P_FORCE_NOMINAL: chain.force_nominal, P_OMEGA_NOMINAL: chain.omega_nominal,
            P_PULL: drv.pull_range * chain.omega_nominal, P_TOL_A: drv.ready_amplitude_tolerance,
            P_TOL_P: drv.ready_phase_tolerance_rad, P_READY_COUNT: drv.ready_count,
            P_THERMAL: float(chain.thermal_on), P_PSD2: chain.thermal_psd[0], P_PSD3: chain.thermal_psd[1],
            P_REGULAR: REGULAR_THRESHOLD, P_UNDAMPED: float(form.undamped), P_N_COEFFS: float(form.linear.n_coeffs),
            P_RAW_RATE: chain.raw_rate_hz}
        params = np.zeros(N_PARAMS)
        for index, value in values.items():
            params[index] = value
        return params

    # ------------------------------------------------------------------ stepping
    def substep(self, end_s: float, inputs: np.ndarray, *_held) -> tuple[list, np.ndarray, np.ndarray]:
        """Step to ``end_s`` through ``kernels.chain_substep``.

        ``inputs``: the (3, B, 3) stack of omega, omega', f (the reference step's separate
        arrays are not needed). Returns (per-instant output tuples, raw times (K,), measured
        tips (B, K, 2)), fresh arrays.
        """
        fused = self.setup()
        _, k, n_odr = self.step(self.kernels.chain_substep, fused, inputs, end_s, 0, self.row_scratch)
        b = self.chain.count
        raw = self.raw_scratch
        times = raw[:k].copy()
        measured = raw[k:k * (1 + 2 * b)].reshape(b, k, 2).copy()
        stamps, rows_f, rows_c, rows_b = (block[:n_odr].copy() for block in self.row_scratch)
        # per instant: rows of fresh output blocks, never modified afterwards
        outs = [(t_o, rows_c[r], rows_f[r, 0], rows_f[r, 1], rows_b[r, 0], rows_b[r, 1], rows_f[r, 2])
                for r, t_o in enumerate(stamps.tolist())]
        return outs, times, measured

    def grid(self, end_s: float) -> tuple[float, int, int, float, int, int]:
        """Return (h, first raw index, K, first offset, first ODR index, ODR instants R).

        Of a sub-step from now to ``end_s``: raw samples origin + j / fs in [now, end), ODR
        instants in (now, end] (what the kernels compute).
        """
        chain = self.chain
        origin = chain.origin_s
        first_index, k, first_offset = chain.raw_samples(end_s)
        odr_index = chain.odr_index
        period = chain.odr_period_s
        bound = end_s + 1e-12
        n_odr = 0
        while origin + (odr_index + n_odr) * period <= bound:
            n_odr += 1
        return end_s - chain.time_s, first_index, k, first_offset, odr_index, n_odr

    def step(self, function, fused: tuple, inputs: np.ndarray, end_s: float, raw_at: int,
             extras: tuple) -> tuple[int, int, int]:
        """Step to ``end_s`` through ``function``.

        ``function``: ``kernels.chain_substep`` or ``triad_substep``; ``extras``: its arguments
        after ``raw_at``, with room for
        :attr:`max_instants` ODR rows), the raw samples written to the raw scratch at ``raw_at``;
        engine steps the closed form does not cover go through the numpy engine. Returns (the
        kernel's status bits, K, ODR instants).
        """
        chain = self.chain
        if fused[4]:                               # closed form possible, draws in the kernel
            result = function(*fused[0], chain.spring, inputs, end_s, chain.time_s, chain.raw_index,
                              chain.odr_index, False, self.draw_scratch, _NO_TIPS, _NO_CARRIER, self.raw_scratch,
                              raw_at, *extras)
            return self.complete(function, fused, inputs, end_s, raw_at, extras, result)
        return self._step_slow(function, fused, inputs, end_s, raw_at, extras, None)

    def complete(self, function, fused: tuple, inputs: np.ndarray, end_s: float, raw_at: int,
                 extras: tuple | None, result: int) -> tuple[int, int, int]:
        """Finish :meth:`step` after its first kernel call (draws in the kernel) returned ``result``.

        Also the batched path's (``_fleet_kernel.py``), which makes that call for many chains at
        once. ``extras`` may be None when ``result`` says the sub-step is done. Returns as
        :meth:`step`.
        """
        chain = self.chain
        if not result & S_NOT_DONE:                # the usual case: the whole sub-step done in the kernel
            k = (result >> R_K_SHIFT) & R_K_MASK
            n_odr = result >> R_ODR_SHIFT
            chain.raw_index += k
            chain.odr_index += n_odr
            chain.bank.time_s += end_s - chain.time_s
            chain.time_s = end_s
            chain.steps += 1
            return result & S_MASK, k, n_odr
        if result & S_MASK == S_CAPACITY:
            self._ensure_scratch(raw_at, (result >> R_K_SHIFT) & R_K_MASK)
            result = None                          # (nothing done: from the start again)
        return self._step_slow(function, fused, inputs, end_s, raw_at, extras, result)

    def _step_slow(self, function, fused, inputs, end_s, raw_at, extras, result):
        """Do :meth:`step` when the kernel cannot do the sub-step alone.

        That is: numpy's draws, scratch to grow, or (``result`` the kernel's status) an engine
        step for the numpy engine.
        """
        chain = self.chain
        arenas, closed = fused[0], fused[1]
        start = chain.time_s
        h, _, k, first_offset, _, _ = self.grid(end_s)
        if result is None:
            self._ensure_scratch(raw_at, k)
            if self.numpy_draws:
                self._numpy_draws_into(h, k, self.draw_scratch)
            result = S_ENGINE
            if closed:
                result = function(*arenas, chain.spring, inputs, end_s, start, chain.raw_index, chain.odr_index,
                                  False, self.draw_scratch, _NO_TIPS, _NO_CARRIER, self.raw_scratch, raw_at,
                                  *extras)
                if result & S_MASK == S_CAPACITY:
                    raise RuntimeError("sensor kernel outputs too small for the sub-step")
        engine_in_kernel = not result & S_ENGINE
        if not engine_in_kernel:
            # the engine step the closed form does not cover: numpy (and LAPACK), then the rest
            tips, carrier = self._engine_numpy(h, inputs, self.draw_scratch, first_offset, k)
            result = function(*arenas, chain.spring, inputs, end_s, start, chain.raw_index, chain.odr_index, True,
                              self.draw_scratch, tips, carrier, self.raw_scratch, raw_at, *extras)
        k = (result >> R_K_SHIFT) & R_K_MASK
        n_odr = result >> R_ODR_SHIFT
        chain.raw_index += k
        chain.odr_index += n_odr
        if engine_in_kernel:
            chain.bank.time_s += end_s - start
        chain.time_s = end_s
        chain.steps += 1
        return result & S_MASK, k, n_odr

    def _numpy_draws_into(self, h: float, k: int, draws: np.ndarray) -> None:
        """Draw the sub-step's normals by numpy into ``draws``.

        Thermal (2, B, 2) if on, then pick-off (B, K, 2), in one call (the same values), for a
        Generator without bit-generator pointers.
        """
        chain = self.chain
        b = chain.count
        n = (4 * b if chain.thermal_on and h > 0 else 0) + (2 * b * k if chain.pickoff_sigma > 0 and k else 0)
        if n:
            chain.rng.standard_normal(out=draws[:n])

    def _ensure_scratch(self, raw_at: int, k: int) -> None:
        """Scratch arrays large enough for a sub-step of K raw samples written at ``raw_at``."""
        b = self.chain.count
        if (raw_at + k * (1 + 2 * b) > self.raw_scratch.size
                or 4 * b + 2 * b * k > self.draw_scratch.size):
            self._grow_scratch(raw_at, k)

    def _grow_scratch(self, raw_at: int, k: int = 0) -> None:
        """Make scratch arrays for sub-steps of K (at least one loop period's) raw samples.

        Written from ``raw_at``; the raw scratch's contents up to ``raw_at`` are kept.
        """
        chain = self.chain
        b = chain.count
        k = max(k, int(chain.config.drive.loop_period_s * chain.raw_rate_hz) + 3)
        raw = np.empty(2 * (raw_at + k * (1 + 2 * b)))
        raw[:raw_at] = self.raw_scratch[:raw_at]
        self.raw_scratch = raw
        self.draw_scratch = np.empty(4 * b + 2 * b * k)

    def _engine_numpy(self, h: float, inputs: np.ndarray, draws: np.ndarray, first_offset: float,
                      k: int) -> tuple[np.ndarray, np.ndarray]:
        """Do the engine step of a sub-step through the numpy engine (``BeamBank.advance``).

        The bank's states stay in the kernels' array. Returns (tips (B, K, 2), carrier (B, K)),
        C-contiguous.
        """
        chain = self.chain
        b = chain.count
        thermal = draws[:4 * b].reshape(2, b, 2) if chain.thermal_on and h > 0 else None
        tip_force, amplitude = chain.tip_forces(h, thermal)
        bank = chain.bank
        states = bank.states
        tips, carrier = bank.advance(h, inputs[0], inputs[1], inputs[2], tip_force, chain.spring, amplitude,
                                     chain.omega, chain.theta, grid=(first_offset, chain.raw_spacing_s, k),
                                     fused=False)
        states[...] = bank.states
        bank.states = states
        return np.ascontiguousarray(tips, dtype=float), np.ascontiguousarray(carrier, dtype=complex)
