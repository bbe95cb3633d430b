#!/usr/bin/env bash
# The C ABI's checks, run by .ci/run (about 30 s once its tools are cached):
#  1. include/idim.h is what cbindgen generates from capi/src;
#  2. the C and C++ examples build with the system's compilers (make -C examples/c) and run
#     at 1 kHz and 4 kHz for 60 s, and 10^6 steps at 4 kHz: no allocation on the control
#     thread, no window skipped, no update late, and the C loop's final parameters equal to
#     `idim ilic examples/c/tx40_ilic.toml`'s (the same scenario in Rust's own loop);
#  3. under AddressSanitizer (gcc) and ThreadSanitizer (the library and Rust's std
#     instrumented by the nightly toolchain, linked with its runtime), clean.
set -euo pipefail
cd "$(dirname "$0")/../.."
TOOLS="${XDG_CACHE_HOME:-$HOME/.cache}/idim-ci/tools"
TARGET="${CARGO_TARGET_DIR:-target}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "== include/idim.h against cbindgen"
if ! [ -x "$TOOLS/bin/cbindgen" ]; then
  cargo install cbindgen --locked --version 0.29.4 --root "$TOOLS" -q
fi
"$TOOLS/bin/cbindgen" -q --config capi/cbindgen.toml --crate idim-capi --output "$tmp/idim.h" capi
if ! diff -u include/idim.h "$tmp/idim.h"; then
  echo "include/idim.h is out of date: cbindgen --config capi/cbindgen.toml --crate idim-capi --output include/idim.h capi" >&2
  exit 1
fi

echo "== the examples"
make -s -C examples/c
./examples/c/ilic_loop --rate 1000 --seconds 60 --chi-out "$tmp/chi_1k.json" | tee "$tmp/c_1k.json"
./examples/c/ilic_loop_cpp --rate 4000 --seconds 60 | tee "$tmp/cpp_4k.json"
./examples/c/ilic_loop --rate 4000 --seconds 250 | tee "$tmp/c_1e6.json"
"$TARGET/release/idim" ilic examples/c/tx40_ilic.toml --json "$tmp/rust_1k.json" --report "$tmp/report" > /dev/null
python3 - "$tmp" <<'PY'
import json, sys
tmp = sys.argv[1]
line = lambda name: json.load(open(f"{tmp}/{name}.json"))
for name in ("c_1k", "cpp_4k", "c_1e6"):
    r = line(name)
    assert r["allocations_on_control_thread"] == 0 and r["frees_on_control_thread"] == 0, (name, r)
    assert r["windows_skipped"] == 0 and r["updates_late"] == 0, (name, r)
    assert r["updates"] > 0 and r["parameter_error_rel"] < 0.05, (name, r)
assert line("c_1e6")["steps"] == 1_000_000
# The C loop's parameters in force at the end: those of the window before the last (the
# last window's update is due 20 ms after the run ends).
rust = line("rust_1k")["windows"][-2]["parameters"]
c = json.load(open(f"{tmp}/chi_1k.json"))
assert c["names"] == [p["name"] for p in rust]
diff = max(abs(a - p["value"]) for a, p in zip(c["chi"], rust))
assert diff == 0.0, f"the C loop's parameters differ from idim ilic's by up to {diff}"
print(f"the C loop's {len(c['chi'])} parameters equal idim ilic's exactly")
PY

echo "== AddressSanitizer"
make -s -C examples/c ilic_loop_asan
ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 ./examples/c/ilic_loop_asan --rate 1000 --seconds 10

echo "== ThreadSanitizer"
rustup component add rust-src --toolchain nightly > /dev/null 2>&1 || true
TSAN_TARGET="${XDG_CACHE_HOME:-$HOME/.cache}/idim-ci/tsan-target"
env CARGO_TARGET_DIR="$TSAN_TARGET" RUSTFLAGS="-Zsanitizer=thread" CARGO_PROFILE_RELEASE_LTO=false \
  CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_OPT_LEVEL=1 CARGO_PROFILE_RELEASE_DEBUG=1 \
  cargo +nightly build -q -Zbuild-std --target x86_64-unknown-linux-gnu -p idim-capi --release
make -s -C examples/c ilic_loop_tsan TSAN_LIB="$TSAN_TARGET/x86_64-unknown-linux-gnu/release/libidim.a" \
  TSAN_RT="$(rustc +nightly --print sysroot)/lib/rustlib/x86_64-unknown-linux-gnu/lib/librustc-nightly_rt.tsan.a"
TSAN_OPTIONS=halt_on_error=1:exitcode=66 ./examples/c/ilic_loop_tsan --rate 1000 --seconds 10
echo "== the C ABI: all checks passed"
