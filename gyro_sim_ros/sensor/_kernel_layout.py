"""The interface of the sensor kernels: row, parameter, flag and result indices of their arrays.

The numba kernels (``kernels.py``) and the Python side that builds and reads their arrays
(``chain.py``, ``_chain_kernel.py``, ``_triad_kernel.py``) both import these names, so the
layout is written once. Pure constants: importing this module does not import numba (the
numpy backend never does).
"""

# --------------------------------------------------------------------------- chain state
# rows of the drive state ``SensorChain.drive_state`` (D_ROWS, B) float
D_PHASE, D_AGC, D_PLL, D_FORCE, D_OMEGA, D_LAST, D_THETA, D_PENDING_DEFL = range(8)
D_ROWS = 8
# rows of the flags ``SensorChain.flags`` (F_ROWS, B) bool
F_READY, F_PENDING_CLIP = range(2)
F_ROWS = 2
# rows of the phasor state ``SensorChain.z_state`` (3, B) complex: last filtered sense phasor
# vs the NCO, last filtered drive phasor vs the NCO, drive phasor through the sense low-pass
Z_SENSE, Z_DRIVE, Z_REF = range(3)
Z_ROWS = 3

# --------------------------------------------------------------------------- chain parameters
# entries of the scalar parameters (N_PARAMS,) of the chain kernels
P_SIGMA, P_FS2, P_FS3, P_LSB2, P_LSB3, P_QUANTISE, P_LENGTH, P_ORIGIN, P_SPACING, P_ODR_PERIOD = range(10)
P_CLOSED, P_SETPOINT, P_AGC_KI, P_AGC_KP, P_PLL_KI, P_PLL_KP, P_U_MAX, P_FORCE_NOMINAL = range(10, 18)
P_OMEGA_NOMINAL, P_PULL, P_TOL_A, P_TOL_P, P_READY_COUNT = range(18, 23)
P_THERMAL, P_PSD2, P_PSD3, P_REGULAR, P_UNDAMPED, P_N_COEFFS, P_RAW_RATE = range(23, 30)
N_PARAMS = 30

# --------------------------------------------------------------------------- chain arenas
# The chain's arrays travel in four arenas (one argument each: a call costs ~0.1 us per array
# argument): F float64, C complex128, I int64, and the flags (F_ROWS, B) bool. I starts with the
# layout: sizes, then offsets into F, C and I.
(L_COUNT, L_COLS, L_BLOCKS, L_SIZE, L_SENSE_SECTIONS, L_DRIVE_SECTIONS, L_PARAMS, L_MATRIX, L_SCALES, L_TIP,
 L_SOS_SENSE, L_SOS_DRIVE, L_KEY, L_INFO, L_STATES, L_DRIVE, L_ZI_SENSE, L_ZI_DRIVE, L_PACKED, L_Z_STATE,
 L_BLOCK_INDEX, L_RUN, L_BITGEN) = range(23)
N_LAYOUT = 23

# entries of a bit generator's pointers (``bit_generator_pointers``), int64 (N_BITGEN,): its C
# next_uint64, next_double and state addresses, and the address of numpy's PCG64 state words
# (0 for any other bit generator: the kernels then call the first two, ``_normal_kernel.py``)
G_NEXT_UINT64, G_NEXT_DOUBLE, G_STATE, G_PCG64 = range(4)
N_BITGEN = 4

# --------------------------------------------------------------------------- per-instant chain outputs
# rows of rows_f (R, 3, B) float and rows_b (R, 2, B) bool
RF_DRIVE_AMP, RF_SENSE_AMP, RF_DEFL = range(3)
RB_READY, RB_CLIP = range(2)

# --------------------------------------------------------------------------- triad
# entries of the triad parameters (N_TRIAD_PARAMS,)
T_ROT_RE, T_ROT_IM, T_SF, T_ZRO, T_LIMIT, T_DEFL_LIMIT, T_PHI, T_GM_SCALE, T_WALK_SCALE, T_BIAS_ACTIVE = range(10)
N_TRIAD_PARAMS = 10
# rows of the bias state (3, B): turn-on bias, Gauss-Markov bias, rate random walk
BIAS_TURN_ON, BIAS_GM, BIAS_WALK = range(3)
# the triad's arenas: TF float64 = R_k^T (B, 3, 3), lever arms (0 or B, 3), the T_* parameters,
# the bias state (3, B); TI int64 = [lever rows] + counts (N_COUNTS,) + the bias Generator's
# pointers (N_BITGEN,); TB bool = the large-deflection state (B,)
TI_LEVER, TI_INCR, TI_BITGEN = 0, 1, 5
TI_SIZE = TI_BITGEN + N_BITGEN
# rows of a triad reading block: fout (R, N_FIELDS, 3) (the GyroReading float fields in order),
# bout (R, N_FLAGS, 3) bool (its flags), extra (R, N_EXTRA): stamp, max |u| / L of each beam, warning flag
O_RATE, O_IN_PHASE, O_QUADRATURE, O_TRUE_RATE, O_DRIVE_AMP, O_SENSE_AMP = range(6)
N_FIELDS = 6
B_READY, B_SATURATED, B_LARGE = range(3)
N_FLAGS = 3
X_STAMP, X_DEFL, X_WARN = 0, 1, 4
N_EXTRA = 5
# counts of one triad sub-step (TI_INCR onwards)
C_SATURATIONS, C_ADC_CLIPS, C_LARGE, C_NOT_READY = range(4)
N_COUNTS = 4

# --------------------------------------------------------------------------- results
# chain_substep / triad_substep return status bits (low byte) + K << R_K_SHIFT + R << R_ODR_SHIFT
# (K raw samples, R ODR instants of the sub-step). Status bits:
S_ENGINE = 1          # the engine step needs the numpy engine: nothing done but the draws
S_COUNTS = 4          # some count of the triad sub-step is non-zero
S_WARN = 8            # some reading has extra[r, X_WARN] set
S_CAPACITY = 16       # an output or scratch array is too small for the sub-step: nothing done
S_NOT_DONE = S_ENGINE | S_CAPACITY
S_EVENTS = S_COUNTS | S_WARN
S_MASK = 0xff
R_K_SHIFT = 8
R_K_MASK = 0xffffff
R_ODR_SHIFT = 32

# --------------------------------------------------------------------------- block stepping
# entries of the block kernels' int state ``ints`` (N_BLOCK_INTS,) int64: next input, next
# sub-step of it, its sub-steps, where its next raw samples go, next reading row, the status of
# the sub-step handed to Python, readings made in the kernel, (raw_at, K) rows of the input so
# far, ODR instants a sub-step can hold
K_INPUT, K_SUB, K_N_SUB, K_RAW_AT, K_ROW, K_RESULT, K_READINGS, K_SEGMENTS, K_MAX_INSTANTS = range(9)
N_BLOCK_INTS = 9
# entries of their float state ``times`` (N_BLOCK_TIMES,): the chain's time, the start of the
# current input's sub-steps, the end of the sub-step handed to Python, the loop period, the ODR
# origin and period
TB_TIME, TB_START, TB_EDGE, TB_LOOP_PERIOD, TB_ORIGIN, TB_ODR_PERIOD = range(6)
N_BLOCK_TIMES = 6
# what a block kernel returns: all inputs done; a sub-step for Python (K_RESULT); the reading
# outputs are full (nothing done for the next sub-step); an input has more sub-steps than the
# segment rows (the caller makes more); a fleet's devices crossed different numbers of ODR instants
BLOCK_DONE, BLOCK_PYTHON, BLOCK_FULL, BLOCK_SPLIT, BLOCK_UNEVEN = range(5)
