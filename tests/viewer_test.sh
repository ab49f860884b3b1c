#!/usr/bin/env bash
# Opens the viewer in headless Chromium: the page must draw (many colours on the canvas) and its
# frame counter must advance while it plays. Writes a screenshot beside the test.
set -u
page=$1
shot=$2
browser=$(command -v chromium || command -v chromium-browser || true)
if [[ -z $browser ]]; then
  if [[ ${CRBM_REQUIRE_VIEWER:-0} == 1 ]]; then echo "chromium is required (CRBM_REQUIRE_VIEWER=1)"; exit 1; fi
  echo "CRBM_SKIP: chromium not installed"
  exit 0
fi
[[ -f $page ]] || { echo "no page $page"; exit 1; }
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
       --disable-component-update --disable-sync --user-data-dir="$profile" --window-size=1000,700)
dom=$(timeout 120 "$browser" "${flags[@]}" --virtual-time-budget=3000 --dump-dom "file://$page" 2>/dev/null)
colours=$(sed -n 's/.*data-colours="\(-\?[0-9]*\)".*/\1/p' <<<"$dom" | head -1)
frame=$(grep -o '<span id="frame">[0-9]*</span>' <<<"$dom" | grep -o '[0-9]\+' | head -1)
echo "colours on the canvas: ${colours:-none}; frame after 3 s of virtual time: ${frame:-none}"
timeout 120 "$browser" "${flags[@]}" --virtual-time-budget=1500 --screenshot="$shot" "file://$page" >/dev/null 2>&1
[[ -s $shot ]] && echo "screenshot: $shot ($(stat -c %s "$shot") bytes)"
ok=1
[[ -n ${colours:-} && $colours -ge 8 ]] || { echo "FAIL: the canvas looks blank"; ok=0; }
[[ -n ${frame:-} && $frame -gt 0 ]] || { echo "FAIL: the frame counter did not advance"; ok=0; }
[[ -s $shot ]] || { echo "FAIL: no screenshot"; ok=0; }
[[ $ok == 1 ]] && echo "viewer OK" && exit 0
exit 1
