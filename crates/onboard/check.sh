#!/usr/bin/env bash
# The onboard allocator's checks beyond `cargo test` (part of the README's test command):
# the crate builds without the standard library for a bare-metal target, its C header is the
# one cbindgen generates from crates/onboard-ffi, and the C example links the static library
# and runs one allocation on the compiled Shrimp.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=target/onboard-check
mkdir -p "$out"

# No std, no alloc: a Cortex-M target has neither.
target=thumbv7em-none-eabihf
if ! rustup target list --installed | grep -qx "$target"; then
    rustup target add "$target"
fi
cargo build -p quasistatic-onboard --target "$target" --release --locked

# The header, generated again by the pinned cbindgen and compared with the checked-in one.
cbindgen_version=0.29.2
cbindgen="$out/tools/bin/cbindgen"
if ! [ -x "$cbindgen" ] || ! "$cbindgen" --version | grep -q "$cbindgen_version"; then
    cargo install cbindgen --version "$cbindgen_version" --locked --root "$out/tools"
fi
"$cbindgen" --quiet --config crates/onboard/cbindgen.toml --output "$out/quasistatic.h" crates/onboard-ffi
if ! diff -u crates/onboard/include/quasistatic.h "$out/quasistatic.h"; then
    echo "crates/onboard/include/quasistatic.h is not what cbindgen generates: regenerate it (see crates/onboard/cbindgen.toml)" >&2
    exit 1
fi

# The C example against the static library, on a compiled rover.
cargo build -p quasistatic-onboard-ffi -p quasistatic-cli --locked
target/debug/quasistatic compile models/shrimp.ron -o "$out/shrimp.qsc" --force
cc -std=c11 -Wall -Wextra -Werror -I crates/onboard/include crates/onboard/examples/c/allocate.c \
    target/debug/libqs_onboard.a -lm -lpthread -ldl -o "$out/allocate"
"$out/allocate" "$out/shrimp.qsc" | tee "$out/allocate.txt"
grep -q "^status optimal, certified 1" "$out/allocate.txt"
grep -q "^torque 5: " "$out/allocate.txt"
# A rover with rolling resistance (the rocker-bogie's): its torques linearised (several times
# from a cold start), certified.
target/debug/quasistatic compile models/rocker_bogie.ron -o "$out/rocker_bogie.qsc" --force
"$out/allocate" "$out/rocker_bogie.qsc" | tee "$out/allocate_rb.txt"
grep -Eq "^status optimal, certified 1, .*, [2-9][0-9]* linearisations" "$out/allocate_rb.txt"
echo "onboard checks passed"
