# Sourced by scripts/test-sanitizers and scripts/fuzz: configures and builds one sanitizer build tree.
#   eddy_sanitizer_build DIR SANITIZERS [TARGET...]
# Uses clang when it is installed (its ASan + UBSan build takes about a third of GCC's time at -O2) and then
# also builds the libFuzzer targets, so one tree serves the sanitizer suite and the fuzzing; GCC otherwise.
# A tree configured with another compiler is configured anew. The long physics runs are built only with
# EDDY_PHYSICS_TESTS=ON (scripts/test-sanitizers sets it for --all and for TSan, which run them).
eddy_sanitizer_build() {
  local build="$1" sanitize="$2"
  shift 2
  local cc=gcc cxx=g++ fuzz=OFF
  if command -v clang++ >/dev/null; then
    cc=clang cxx=clang++
    [ "$sanitize" = address,undefined ] && fuzz=ON
  fi
  if [ -f "$build/CMakeCache.txt" ] &&
    ! grep -q "^CMAKE_CXX_COMPILER:[A-Z]*=.*$cxx\$" "$build/CMakeCache.txt"; then
    echo "$build was configured with another compiler; configuring it anew with $cxx" >&2
    rm -rf "$build"
  fi
  CC=$cc CXX=$cxx cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DEDDY_SANITIZE="$sanitize" \
    -DEDDY_BUILD_TESTS=ON -DEDDY_BUILD_BENCH=OFF -DEDDY_BUILD_FUZZ=$fuzz \
    -DEDDY_BUILD_PHYSICS_TESTS="${EDDY_PHYSICS_TESTS:-OFF}" >/dev/null
  cmake --build "$build" --parallel "${EDDY_JOBS:-$(nproc)}" ${1:+--target "$@"}
}
