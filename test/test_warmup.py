"""``gyro-sim warmup``: the numba kernel cache of the installed package, and the node's start-up notice.

``make install`` runs ``gyro-sim warmup`` after (re)installing the package into .venv; the
node started from .venv (through lib/gyro_sim_ros, as ``ros2 run`` does) must then load every
kernel from the installed package's cache and compile none (numba's NUMBA_DEBUG_CACHE output
says which files it loads and saves). An empty NUMBA_CACHE_DIR stands for a fresh install.
The compile itself is not repeated here: `make install` has just done it (and prints it).
"""
import os
import subprocess
import time

import pytest
from conftest import VENV, make_ros_env
from node_harness import Proc

from gyro_sim_ros.sensor import warmup

INSTALLED = next(VENV.glob('lib/python3*/site-packages'), VENV) / 'gyro_sim_ros'


def _gyro_sim(venv_bin, *args, env=None, timeout=300):
    return subprocess.run([str(venv_bin / 'gyro-sim'), *args], env=env or make_ros_env(), capture_output=True,
                          text=True, timeout=timeout)


def test_startup_notice_says_what_and_how_long(monkeypatch):
    monkeypatch.delenv('GYRO_SIM_NO_NUMBA', raising=False)
    compiling = warmup.notice_for(False)
    assert 'compiling the numba kernels' in compiling and f'~{warmup.COMPILE_ESTIMATE_S:.0f} s' in compiling
    assert 'gyro-sim warmup' in compiling and 'calibration' in compiling
    cached = warmup.notice_for(True)
    assert 'from their cache' in cached and 'compiling' not in cached
    unknown = warmup.notice_for(None)
    assert 'unless cached' in unknown and 'compiled once per install' in unknown


def test_startup_notice_on_the_numpy_backend(monkeypatch):
    monkeypatch.setenv('GYRO_SIM_NO_NUMBA', '1')
    assert warmup.kernel_cache_status() is None
    assert warmup.startup_notice().startswith('preparing the sensor (numpy backend)')


def test_check_reports_an_empty_cache(venv_bin, tmp_path):
    env = {**make_ros_env(), 'NUMBA_CACHE_DIR': str(tmp_path / 'numba_cache')}
    r = _gyro_sim(venv_bin, 'warmup', '--check', env=env)
    assert r.returncode == 1, r.stdout + r.stderr
    assert f'numba kernels of {INSTALLED}: not cached' in r.stdout, r.stdout


def test_make_install_warmed_the_installed_package(venv_bin):
    r = _gyro_sim(venv_bin, 'warmup', '--check')
    assert r.returncode == 0, f'{r.stdout}{r.stderr}: run `make install` (it runs `gyro-sim warmup`)'
    assert f'numba kernels of {INSTALLED}: cached' in r.stdout, r.stdout


@pytest.mark.slow
@pytest.mark.ros
def test_installed_node_loads_the_warmed_cache(venv_bin, tmp_path):
    """gyro_node from .venv/lib/gyro_sim_ros: says it loads the kernels, loads them from .venv, compiles none."""
    if _gyro_sim(venv_bin, 'warmup', '--check').returncode != 0:
        pytest.fail('the installed kernels are not cached: run `make install` (it runs `gyro-sim warmup`)')
    env = {**make_ros_env(), 'NUMBA_DEBUG_CACHE': '1', 'PYTHONUNBUFFERED': '1'}
    start = time.monotonic()
    node = Proc('gyro_node', [VENV / 'lib' / 'gyro_sim_ros' / 'gyro_node'], env, tmp_path)
    try:
        while 'gyro_node ready' not in node.log():
            assert node.alive(), node.log()
            assert time.monotonic() - start < 180.0, node.log()
            time.sleep(0.2)                 # polling the node's own output for its ready line
    finally:
        code = node.stop(timeout=20.0)
    log = node.log()
    assert code == 0, log
    assert 'preparing the sensor: numba kernels from their cache' in log, log
    saved = [line for line in log.splitlines() if '[cache] data saved' in line]
    loaded = [line.split("'")[1] for line in log.splitlines() if '[cache] data loaded' in line]
    assert not saved, saved                                          # nothing compiled
    assert loaded and all(path.startswith(str(INSTALLED) + os.sep) for path in loaded), loaded


@pytest.mark.slow
def test_warmup_after_make_install_loads_everything(venv_bin):
    """A new process on the warmed install: every kernel the node calls loaded, none compiled.

    (A fresh cache compiled by `warmup` is what `make install` prints: "18 compiled, 0 loaded";
    compiling again here would cost a minute or more for no more information.)
    """
    r = _gyro_sim(venv_bin, 'warmup')
    assert r.returncode == 0, r.stdout + r.stderr
    assert f'numba kernels: 0 compiled, {len(warmup.WARMED_KERNELS)} loaded from the cache' in r.stdout, r.stdout
    assert f'cache: {INSTALLED / "physics" / "__pycache__"}, {INSTALLED / "sensor" / "__pycache__"}' in r.stdout


# Run by the installed package (cwd outside the repo), as the node runs: the node's warm-up of
# a throw-away triad, then the node's pipeline through input that leaves the output grid
# (stamp jitter, dropped input, a pause, a jump to wall time, a jump back, changing motion).
# Prints every kernel that took a new signature (compiled or loaded) after the warm-up.
INPUT_PATHS = """
import importlib, math, random, sys
from gyro_sim_ros.bag.replay import node_pipeline
from gyro_sim_ros.motion_input import RawSample
from gyro_sim_ros.physics.backend import cached_dispatchers
from gyro_sim_ros.pipeline import MODEL_T0_NS
from gyro_sim_ros.sensor import GyroTriad, SensorConfig
from gyro_sim_ros.sensor.calibration import cached_calibration
from gyro_sim_ros.sensor.warmup import KERNEL_MODULES, exercise_triad

def signatures():
    return {d.py_func.__name__: len(d.signatures) for m in KERNEL_MODULES
            for d in cached_dispatchers(vars(importlib.import_module(m)))}

config = SensorConfig()
calibration = cached_calibration(config, sys.argv[1]).calibration
make = lambda t: GyroTriad(config, seed=0, start_time_s=t, calibration=calibration)
exercise_triad(make(0.0))
before = signatures()
pipeline = node_pipeline(config, calibration, 0)
pipeline.spare = make(MODEL_T0_NS / 1e9)
rng = random.Random(1)
def push(ns, k):
    w = 0.3 + 0.2 * math.sin(k * 1e-2)
    pipeline.push(RawSample(ns / 1e9, (0.1, -w, w), (0.0, 0.0, 0.0), frame_id='base_link'), ns)
t0, wall = 1000 * 10**9, 1_800_000_000 * 10**9
for k in range(600):
    if rng.random() < 0.1:
        continue                                       # dropped input
    push(t0 + k * 10**6 + rng.randrange(-300_000, 300_000), k)   # jittery stamps
for k in range(300):
    push(wall + k * 10**6, k)                          # a skip (off the grid), then wall time
for k in range(300):
    push(t0 + k * 10**6, k)                            # back to sim time: a reset
after = signatures()
print({name: (before[name], n) for name, n in after.items() if n != before[name]})
print('skips', pipeline.skips, 'resets', pipeline.resets)
"""


@pytest.mark.slow
def test_the_warm_up_covers_every_kernel_path_of_the_input(venv_python, tmp_path):
    """After the node's warm-up no input takes a kernel it has not loaded (issue 14's stall).

    Before, a skip's step (one mean input period, off the output grid) ran a near-resonant
    sub-step whose numpy-engine kernels the warm-up had not touched: numba compiled them inside
    the input callback, and the node handled no input for 15-40 s.
    """
    r = subprocess.run([str(venv_python), '-c', INPUT_PATHS, str(tmp_path / 'calibration.pkl')],
                       cwd=tmp_path, env=make_ros_env(), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    new_signatures, counts = r.stdout.splitlines()[-2:]
    assert counts == 'skips 1 resets 1', r.stdout
    assert new_signatures == '{}', f'kernels first used after the warm-up: {new_signatures}'


# Run by the installed package, as a `population replay` worker runs: sampled devices (other
# configurations than the warm-up's) in a GyroFleet behind gyro_node's pipeline, with jittery and
# dropped input. Prints the fleet kernel module's signatures taken after the warm-up's fleet, and
# what this process compiled (numba's cache misses) in every kernel module.
FLEET_PATHS = """
import importlib, math, random, sys
from gyro_sim_ros.bag.replay import pipeline_of
from gyro_sim_ros.motion_input import RawSample
from gyro_sim_ros.physics.backend import cached_dispatchers
from gyro_sim_ros.pipeline import MODEL_T0_NS
from gyro_sim_ros.population.sampling import sample_device
from gyro_sim_ros.population.tolerances import load_tolerances
from gyro_sim_ros.sensor import SensorConfig
from gyro_sim_ros.sensor.calibration import cached_calibration
from gyro_sim_ros.sensor.fleet import GyroFleet, nominal_calibration
from gyro_sim_ros.sensor.warmup import KERNEL_MODULES, exercise_fleet

def dispatchers():
    return [d for m in KERNEL_MODULES for d in cached_dispatchers(vars(importlib.import_module(m)))]

def signatures():
    return {d.py_func.__name__: len(d.signatures) for d in dispatchers()}

nominal = SensorConfig()
calibration = cached_calibration(nominal, sys.argv[1]).calibration
exercise_fleet(nominal, calibration)
before = signatures()
tolerances = load_tolerances('surface_micromachined', nominal)
configs = [sample_device(tolerances, nominal, 3, i)[0] for i in range(3)]
make = lambda t: GyroFleet.build(configs, [5, 6, 7], t, [nominal_calibration(calibration, c) for c in configs])
pipeline = pipeline_of(make, nominal.electronics.output_rate_hz)
rng = random.Random(2)
t0 = 1000 * 10**9
for k in range(300):
    if rng.random() < 0.1:
        continue                                       # dropped input
    w = 0.3 + 0.2 * math.sin(k * 1e-2)
    ns = t0 + k * 10**6 + rng.randrange(-300_000, 300_000)
    pipeline.push(RawSample(ns / 1e9, (0.1, -w, w), (0.0, 0.0, 0.0), frame_id='base_link'), ns)
after = signatures()
print({name: (before[name], n) for name, n in after.items() if n != before[name]})
print('compiled', sum(sum(d.stats.cache_misses.values()) for d in dispatchers()))
"""


@pytest.mark.slow
def test_the_warm_up_covers_the_fleet_of_population_replay(venv_python, tmp_path):
    """After `make install` a population's fleet compiles nothing: warm_up loaded the fleet kernel.

    Before, `gyro-sim warmup` left `fleet_kernels` out and the first `population replay` of an
    install (and each Dask worker of a fresh cache) compiled it for 1-2 min.
    """
    r = subprocess.run([str(venv_python), '-c', FLEET_PATHS, str(tmp_path / 'calibration.pkl')],
                       cwd=tmp_path, env=make_ros_env(), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    new_signatures, compiled = r.stdout.splitlines()[-2:]
    assert new_signatures == '{}', f'kernels first used after the fleet warm-up: {new_signatures}'
    assert compiled == 'compiled 0', f'{compiled}: run `make install` (it runs `gyro-sim warmup`)'


# The block paths (update_block of a triad and of a fleet) after the warm-up: a calm block, jittery
# stamps with gaps and repeats, saturation and large deflection (sub-steps handed back), a tip
# spring (numpy engine steps in mid-block), three devices. Prints kernels that took a new signature.
BLOCK_PATHS = """
import importlib, sys
import numpy as np
from gyro_sim_ros.physics.backend import cached_dispatchers
from gyro_sim_ros.physics.motion import MotionBlock
from gyro_sim_ros.sensor import GyroTriad, SensorConfig
from gyro_sim_ros.sensor.calibration import cached_calibration
from gyro_sim_ros.sensor.fleet import GyroFleet
from gyro_sim_ros.sensor.warmup import KERNEL_MODULES, exercise_block, exercise_triad
""" + INPUT_PATHS[INPUT_PATHS.index("def signatures"):INPUT_PATHS.index("config = ")] + """
config = SensorConfig()
calibration = cached_calibration(config, sys.argv[1]).calibration
exercise_triad(GyroTriad(config, seed=0, start_time_s=0.0, calibration=calibration))
exercise_block(config, calibration)
before = signatures()
rng = np.random.default_rng(1)
gaps = 1e-3 + rng.uniform(-3e-4, 3e-4, 700)
gaps[[100, 300]] = 5e-3                                # several sub-steps
gaps[200] = 0.0                                        # a repeated stamp
stamps = np.cumsum(gaps)
rates = np.where(np.arange(700)[:, None] > 500, 100.0, 0.3) * np.ones((700, 3))
motions = MotionBlock(np.zeros((700, 3)), np.full((700, 3), 1e3), rates, np.zeros((700, 3)), np.zeros((700, 3)))
triad = GyroTriad(config, seed=1, start_time_s=0.0, calibration=calibration)
triad.update_block(stamps, motions)
fleet = GyroFleet.build([config] * 3, [1, 2, 3], 0.0, [calibration] * 3)
fleet.triads[2].set_electrostatic_springs(0.01, 0.02)
fleet.update_block(stamps[:200], MotionBlock(*(getattr(motions, f)[:200] for f in
                   ("velocity", "acceleration", "angular_velocity", "angular_acceleration", "gravity"))))
after = signatures()
print({name: (before[name], n) for name, n in after.items() if n != before[name]})
print(triad.counters["saturations"] > 0, fleet.unbatched_substeps.tolist() == [0, 0, fleet.triads[2].chain.steps])
"""


@pytest.mark.slow
def test_the_warm_up_covers_every_kernel_path_of_a_block(venv_python, tmp_path):
    """After the warm-up no update_block (triad or fleet) takes a kernel signature it has not loaded."""
    r = subprocess.run([str(venv_python), '-c', BLOCK_PATHS, str(tmp_path / 'calibration.pkl')],
                       cwd=tmp_path, env=make_ros_env(), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    new_signatures, events = r.stdout.splitlines()[-2:]
    assert events == 'True True', r.stdout          # saturations; every sub-step of the spring device in numpy
    assert new_signatures == '{}', f'kernels first used after the warm-up: {new_signatures}'
