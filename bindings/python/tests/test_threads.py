"""pytest for long calls: they release the GIL (two Python threads overlap on two cores) and
Ctrl-C cancels them (KeyboardInterrupt within 0.5 s, and the next call works)."""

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


def overlap_of_two_long_calls():
    """The time two threads' calls were under way together, over the longer call's span."""
    barrier = threading.Barrier(2)
    spans, sizes = [None, None], [None, None]

    def one_core_call(i):
        with digilap.Context(threads=1):
            barrier.wait()
            start = time.perf_counter()
            sizes[i] = long_call()
            spans[i] = (start, time.perf_counter())

    threads = [threading.Thread(target=one_core_call, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sizes[0] == sizes[1] and sizes[0] > 1_500_000
    last_start = max(s for s, _ in spans)
    first_end = min(e for _, e in spans)
    longest = max(e - s for s, e in spans)
    return (first_end - last_start) / longest, spans


def test_two_threads_run_two_long_calls_at_once():
    # Each thread records when its call started and ended. Were the GIL held during a call,
    # the second thread could not even start its call (a Python statement) before the first
    # one ended; released, both calls are under way at once. Released, the two calls run
    # together for nearly all of each (on one core or two); held, the second thread's span
    # holds both calls and shares under half of it with the first (measured with
    # ctypes.PyDLL, which keeps the GIL: 0.46 every time). A machine busy with other work can
    # delay one thread's start (0.73 seen once under a parallel build): up to three tries.
    seen = []
    for _ in range(3):
        overlap, spans = overlap_of_two_long_calls()
        seen.append((overlap, spans))
        if overlap > 0.75:
            return
    pytest.fail(f"the calls overlapped for {[round(o, 3) for o, _ in seen]} of the longer one: {seen}")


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
