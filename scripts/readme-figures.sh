#!/usr/bin/env bash
# Regenerates every figure of the README from the tool: runs the commands behind them and
# writes the values between the README's `<!-- fig:NAME -->` and `<!-- table:NAME -->`
# markers (crates/cli/tests/readme_figures.rs, which CI runs without UPDATE_README to check
# that none is stale).
set -euo pipefail
cd "$(dirname "$0")/.."
UPDATE_README=1 cargo test --locked -p quasistatic-cli --test readme_figures -- every_figure
git --no-pager diff --stat -- README.md
