"""The cache of arrays made from matrices (aeroelastic.solvers.content_cache): kept by every input's bytes,
bounded in bytes, least recently used out first, an error kept out."""

import numpy as np
import pytest

from aeroelastic.solvers.content_cache import ContentCache, content_key


def test_a_key_tells_apart_every_input_the_result_is_made_from():
    a = np.arange(6.0)
    assert content_key(a, 1.0) == content_key(a.copy(), 1.0)
    # the same bytes in another shape or type, another value, another parameter: other keys
    assert content_key(a) != content_key(a.reshape(2, 3))
    assert content_key(a) != content_key(a.view(np.int64))
    assert content_key(a) != content_key(a + np.finfo(float).eps * 8)
    assert content_key(a, None) != content_key(a, 1.0)


def test_kept_results_stay_within_the_budget_the_least_recently_used_out_first():
    entry = 8 * 100  # a result of 100 floats, its key's few bytes aside
    cache = ContentCache(budget=3 * entry + 400)
    made = []

    def make(i):
        return lambda: made.append(i) or np.full(100, float(i))

    for i in range(3):
        cache.made(content_key(i), make(i))
    cache.made(content_key(0), make(0))  # a hit: 0 is now the most recently used
    cache.made(content_key(3), make(3))  # over the budget: 1, the least recently used, goes
    assert made == [0, 1, 2, 3] and len(cache) == 3 and cache.size <= cache.budget
    cache.made(content_key(1), make(1))
    assert made[-1] == 1
    hit = cache.made(content_key(3), make(3))
    assert made.count(3) == 1 and hit[0] == 3.0 and not hit.flags.writeable  # a caller cannot change it


def test_an_error_is_raised_and_nothing_kept():
    cache = ContentCache()

    def fail():
        raise ValueError("no")

    with pytest.raises(ValueError, match="no"):
        cache.made(content_key(1), fail)
    assert len(cache) == 0 and cache.size == 0
