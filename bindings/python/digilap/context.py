"""``Context``: threads, progress and cancellation of the calls made inside it."""

from __future__ import annotations

from typing import Callable, Optional

from ._native import *  # noqa: F401,F403 (the binding's internals)


class Context(_Handle, _Callbacks):
    """Where calls run: ``threads`` worker threads (0: one per core; 1: one core), a
    ``progress(fraction, stage)`` callable and a ``memory_budget`` in bytes (0: none).

    Calls made inside ``with ctx:`` run on the context's threads; ``progress`` is called from
    the calling thread (at the start with 0, about every 40 ms, and with 1 on success).
    Returning ``False`` from it cancels the call (``DigilapError`` ``CANCELLED``); an exception
    it raises (``KeyboardInterrupt`` included) cancels the call and is re-raised by it. A
    large allocation above the budget raises ``TOO_LARGE`` before anything is allocated. One
    call at a time per context; contexts nest (the innermost applies).
    """

    _kind = "context"

    def __init__(self, threads: int = 0,
                 progress: Optional[Callable[[float, str], Optional[bool]]] = None,
                 memory_budget: int = 0) -> None:
        options = _ContextOptions()
        _check(_F["context_options_default"](_c.byref(options), _c.sizeof(options)))
        options.threads = int(threads)
        options.memory_budget = int(memory_budget)
        self._tokens = []
        if progress is not None:
            self._callback = progress
            # Kept alive as long as the C context, which calls it.
            self._trampoline = _PROGRESS(self._report)
            options.progress = self._trampoline
        super().__init__(_new(_F["context_new"], _c.byref(options)))

    def _report(self, _user, fraction, stage):
        return self._guard(self._progress, fraction, stage)

    def _progress(self, fraction, stage):
        go_on = self._callback(fraction, stage.decode("utf-8", "replace"))
        return 1 if go_on is False else 0

    @property
    def threads(self) -> int:
        """The number of worker threads of the context's pool."""
        n = _c.c_size_t()
        _check(_F["context_threads"](self.handle, _c.byref(n)))
        return n.value

    def __enter__(self) -> "Context":
        self._tokens.append(_CURRENT.set(self))
        return self

    def __exit__(self, *exc: object) -> bool:
        _CURRENT.reset(self._tokens.pop())
        return False
