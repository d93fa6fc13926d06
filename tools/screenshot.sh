#!/usr/bin/env bash
# Screenshot a built page with headless Chromium: tools/screenshot.sh book/gridworld_demo out.png [height]
set -euo pipefail
page="$1"; out="$2"; height="${3:-4000}"
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$(mktemp -d)" --hide-scrollbars --window-size=1280,"$height" \
  --screenshot="$out" "file://$(pwd)/_build/html/${page}.html" 2>/dev/null
