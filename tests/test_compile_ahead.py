"""cpgait.pipeline.ahead: kernels handed to a helper process are compiled there into numba's cache
(this process then loads them), only when numba really compiles, and not at all when turned off."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

KERNELS = textwrap.dedent('''
    from numba import njit

    @njit(cache=True)
    def here(x):
        return x * 2.0 + 1.0

    @njit(cache=True)
    def there(x):
        return x * 3.0 - 1.0
''')

PROBE = textwrap.dedent('''
    import json, sys
    from numba import types
    sys.path.insert(0, sys.argv[1])
    import ahead_kernels as k
    from cpgait.pipeline.ahead import CompileAhead
    with CompileAhead([(k.there, (types.float64,))]) as ahead:
        k.here.compile((types.float64,))
    ahead.wait()
    value = k.there(2.0)
    print(json.dumps({"started": ahead.process is not None, "value": value,
                      "hits": k.there.stats.cache_hits.total(), "misses": k.there.stats.cache_misses.total()}))
''')


def _probe(tmp_path, cache: str, **env) -> dict:
    (tmp_path / "ahead_kernels.py").write_text(KERNELS)
    path = os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])   # the helper imports the kernels too
    environ = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / cache), "PYTHONPATH": path, **env}
    out = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path)], env=environ, capture_output=True, text=True,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="compiling ahead needs a second core")
def test_a_kernel_handed_ahead_is_compiled_by_the_helper_and_loaded_here(tmp_path):
    got = _probe(tmp_path, "cache")
    assert got["started"] and got["value"] == 5.0
    assert (got["hits"], got["misses"]) == (1, 0)   # the helper compiled it: this process loaded it
    warm = _probe(tmp_path, "cache")                  # everything cached: no compile, no helper
    assert not warm["started"] and (warm["hits"], warm["misses"]) == (1, 0)


def test_turned_off_this_process_compiles_it_itself(tmp_path):
    got = _probe(tmp_path, "cache", CPGAIT_COMPILE_AHEAD="0")
    assert not got["started"] and got["value"] == 5.0
    assert (got["hits"], got["misses"]) == (0, 1)
