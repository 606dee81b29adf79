"""pytest for long calls: they release the GIL (two Python threads overlap on two cores) and
Ctrl-C cancels them (KeyboardInterrupt within 0.5 s, and the next call works)."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import pytest

import digilap

# A call of about a second on one core: the surface of a sphere digitized at h = 1/400 by
# bricks (about 1.9 million surfels).
def long_call():
    surface = digilap.Surface.from_shape(digilap.Shape("sphere"), 1 / 400)
    return surface.size


def timed(fn):
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_two_threads_run_two_long_calls_at_once():
    def one_core_call(out, i):
        with digilap.Context(threads=1):
            out[i] = long_call()

    out = [None, None]
    one = timed(lambda: one_core_call(out, 0))
    threads = [threading.Thread(target=one_core_call, args=(out, i)) for i in range(2)]

    def both():
        for t in threads:
            t.start()
        for t in threads:
            t.join()

    two = timed(both)
    assert out[0] == out[1] and out[0] > 1_500_000
    # Serialised by the GIL, two calls would take 2 × one; overlapping, about one.
    assert two < 1.5 * one, f"one call {one:.2f} s, two in parallel {two:.2f} s"


CHILD = textwrap.dedent("""
    import signal
    # As in an interactive session (a background job of a script inherits SIGINT ignored).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import digilap
    print("ready", flush=True)
    try:
        # Far longer than the test waits: only Ctrl-C ends it early.
        digilap.Surface.from_shape(digilap.Shape("sphere"), 1 / 2000)
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        small = digilap.Surface.from_shape(digilap.Shape("sphere"), 0.1)
        print(small.size, flush=True)
""")


def test_ctrl_c_cancels_a_long_call_and_the_next_call_works():
    child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        line = child.stdout.readline().strip()
        latency = time.perf_counter() - sent
        assert line == "interrupted", line
        assert latency < 0.5, f"KeyboardInterrupt {latency:.3f} s after Ctrl-C"
        # The library's state is intact: the next call gives the README's count at h = 0.1.
        assert child.stdout.readline().strip() == "1854"
        assert child.wait(timeout=30) == 0
    finally:
        child.kill()
