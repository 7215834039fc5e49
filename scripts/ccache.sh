# Sourced by scripts/build.sh and scripts/fuzz.sh: ccache when the machine has it (optional; CI
# does not need it), shared by every checkout. Sets LAUNCHER to the CMake arguments to add.
LAUNCHER=()
if command -v ccache >/dev/null 2>&1; then
  export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
