#!/bin/sh
# Install what the test suite needs: the package with its [test] extra (pytest, viser, playwright, ...)
# and, for the browser tests (marker browser), Debian's chromium. Playwright drives that browser
# (its own browser download is not used). Without chromium the browser tests are skipped, saying why.
#   sh tests/setup.sh && python -m pytest -q
set -e
cd "$(dirname "$0")/.."
python -m pip install -e '.[test]'
if command -v chromium >/dev/null 2>&1 || [ -x /usr/bin/chromium ]; then
    echo "tests/setup.sh: chromium found: the browser tests will run"
elif command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    apt-get update && apt-get install -y --no-install-recommends chromium
    echo "tests/setup.sh: chromium installed: the browser tests will run"
else
    echo "tests/setup.sh: no chromium and no apt-get as root: the browser tests (marker browser) will be skipped"
fi
