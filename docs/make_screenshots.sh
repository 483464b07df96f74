#!/usr/bin/env bash
# Regenerates the README's two pictures from the built-in default (the Sawyer among the thesis's
# three spheres, `poe plan` with no task flags), with headless Chromium:
#   docs/viewer.png  the HTML viewer (`poe view`) at t = 5 s, near the closest approach
#   docs/report.png  the SVG report (`poe plan --report`)
# Run from anywhere: bash docs/make_screenshots.sh. Needs Debian's chromium (./test.sh installs it).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p poe-cli --locked
poe=target/release/poe
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$poe" -q plan -o "$tmp/plan.mcap" --report "$tmp/report.svg" >/dev/null
"$poe" -q view "$tmp/plan.mcap" -o "$tmp/plan.html" >/dev/null
shoot() { # URL OUT.png WIDTH HEIGHT
    chromium --headless --no-sandbox --use-angle=swiftshader --enable-unsafe-swiftshader \
        --user-data-dir="$tmp/profile" --hide-scrollbars --window-size="$3,$4" \
        --virtual-time-budget=5000 --screenshot="$2" "$1" >/dev/null 2>&1
    [ -s "$2" ] || { echo "error: no screenshot $2" >&2; exit 1; }
}
shoot "file://$tmp/plan.html#t=5" docs/viewer.png 1400 900
# The report's height: its SVG height attribute.
height=$(grep -o 'height="[0-9]*"' "$tmp/report.svg" | head -1 | tr -dc 0-9)
shoot "file://$tmp/report.svg" docs/report.png 1400 "$height"
echo "wrote docs/viewer.png and docs/report.png"
