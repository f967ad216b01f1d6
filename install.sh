#!/usr/bin/env bash
# Install Myriapod and what its renderer needs on a fresh Debian/Ubuntu machine.
#   bash install.sh        # the tool
#   bash install.sh test   # the tool and the test tools
# Mitsuba's fast CPU back end (llvm_ad_rgb) needs a libLLVM its JIT can use:
# Debian's libllvm15 crashes it, libllvm19 works. Without one the renderer
# falls back to the slower scalar_rgb variant (with a warning), so a failed
# apt-get is reported but does not stop the install.
set -euo pipefail
cd "$(dirname "$0")"

if ! ls /usr/lib/*/libLLVM.so.19* /usr/lib/*/libLLVM-19.so* >/dev/null 2>&1; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "install.sh: installing libllvm19 for Mitsuba's LLVM back end"
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libllvm19; } >/dev/null \
      || echo "install.sh: warning: could not install libllvm19; renders will use the slower scalar_rgb variant"
  else
    echo "install.sh: warning: libLLVM 19 not found and apt-get not usable; renders will use scalar_rgb"
  fi
fi

extra=""
[ "${1:-}" = "test" ] && extra="[test]"
python3 -m pip install --quiet --disable-pip-version-check -e ".${extra}"
