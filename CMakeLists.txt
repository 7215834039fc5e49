# jointfit: one CMakeLists for the native build (g++: core library, GoogleTest suites,
# benchmarks, the reproduction program, fuzz targets with clang) and, under emcmake, the
# WebAssembly module (core + one bindings file). scripts/build.sh runs both (CONTRIBUTING.md).
cmake_minimum_required(VERSION 3.21)
project(jointfit CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(JOINTFIT_FUZZ "Build the libFuzzer targets (needs CMAKE_CXX_COMPILER=clang++-14)" OFF)

if(EMSCRIPTEN)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE NO_CMAKE_FIND_ROOT_PATH)
  set(CMAKE_CXX_LINKER_LAUNCHER ${CMAKE_COMMAND} -E env NODE_PATH=/usr/share/nodejs)
  # Native WebAssembly exceptions: zero-cost try/catch. (-fexceptions routes every call inside a
  # function with cleanups through JavaScript invoke_* trampolines, which made the core ~5x slower.)
  add_compile_options(-fwasm-exceptions)
  add_link_options(-fwasm-exceptions)
  # Post-MVP features every current browser and Node >= 16 run: saturating float-to-int
  # conversions (without them each (int)x is a range check and a branch: the histograms of the
  # Schwartz averages are full of them), 128-bit SIMD (auto-vectorised loops; no reassociation,
  # so results are unchanged). (-mbulk-memory fails to link in Emscripten 3.1.6: wasm-ld asks
  # for atomics once thread-local storage is present.)
  # Together about 30% faster on the reproduction grid, with bit-identical results.
  add_compile_options(-mnontrapping-fptoint -msimd128)
  add_link_options(-mnontrapping-fptoint -msimd128)
  # Link-time optimisation: inlines across the core's files (the QCP fit into the pose loop, the
  # random number generator into the simulation); ~4% on the grid, results unchanged.
  add_compile_options(-flto)
  add_link_options(-flto)
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

# ---- the core: pure C++17/Eigen, no Emscripten headers ----------------------------------
file(GLOB_RECURSE JOINTFIT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/wasm/core/*.cpp)
add_library(jointfit_core STATIC ${JOINTFIT_CORE_SOURCES})
target_include_directories(jointfit_core PUBLIC ${CMAKE_SOURCE_DIR}/wasm/core)
target_link_libraries(jointfit_core PUBLIC Eigen3::Eigen)
target_compile_definitions(jointfit_core PUBLIC EIGEN_MPL2_ONLY)
if(NOT EMSCRIPTEN AND NOT JOINTFIT_FUZZ)
  target_compile_options(jointfit_core PRIVATE -Wall -Wextra)
endif()
if(NOT EMSCRIPTEN)
  # The core never reads errno: without it g++ computes std::sqrt as one instruction, with no
  # call for a negative argument, and can vectorise loops that take square roots (the frame
  # pairs' helical axes: 69 -> 27 ns a pair). The values are the same (IEEE square root). Clang
  # for WebAssembly has no math errno by default.
  target_compile_options(jointfit_core PRIVATE -fno-math-errno)
endif()

if(EMSCRIPTEN)
  # ---- the WebAssembly module: one self-contained ES module (wasm embedded) -------------
  add_executable(jointfit_wasm ${CMAKE_SOURCE_DIR}/wasm/bindings/bindings.cpp)
  target_link_libraries(jointfit_wasm PRIVATE jointfit_core)
  target_link_options(jointfit_wasm PRIVATE --bind -sMODULARIZE=1 -sEXPORT_ES6=1
    -sEXPORT_NAME=createJointfit -sSINGLE_FILE=1 -sENVIRONMENT=web,worker
    -sALLOW_MEMORY_GROWTH=1 -sMAXIMUM_MEMORY=4GB -sDYNAMIC_EXECUTION=0 -sINITIAL_MEMORY=64MB)
  set_target_properties(jointfit_wasm PROPERTIES OUTPUT_NAME jointfit SUFFIX ".mjs")
  add_custom_command(TARGET jointfit_wasm POST_BUILD COMMAND ${CMAKE_COMMAND} -E copy
    $<TARGET_FILE:jointfit_wasm> ${CMAKE_SOURCE_DIR}/web/src/wasm/jointfit.mjs)
  # The SARA rows of jointfit_bench as a Node program (npm run bench: the core's own wasm, "wasm-core").
  add_executable(jointfit_bench_wasm EXCLUDE_FROM_ALL ${CMAKE_SOURCE_DIR}/wasm/tools/bench.cpp)
  target_link_libraries(jointfit_bench_wasm PRIVATE jointfit_core)
  target_link_options(jointfit_bench_wasm PRIVATE -sENVIRONMENT=node -sALLOW_MEMORY_GROWTH=1 -sSINGLE_FILE=1 -sNODERAWFS=1)
  set_target_properties(jointfit_bench_wasm PROPERTIES SUFFIX ".cjs")
  # The grid's per-stage profile as a Node program (wasm/tools/native_grid_profile.cpp), on demand.
  add_executable(jointfit_grid_profile EXCLUDE_FROM_ALL ${CMAKE_SOURCE_DIR}/wasm/tools/native_grid_profile.cpp)
  target_link_libraries(jointfit_grid_profile PRIVATE jointfit_core)
  target_link_options(jointfit_grid_profile PRIVATE -sENVIRONMENT=node -sALLOW_MEMORY_GROWTH=1 -sSINGLE_FILE=1)
  set_target_properties(jointfit_grid_profile PROPERTIES SUFFIX ".cjs")
elseif(JOINTFIT_FUZZ)
  # ---- libFuzzer targets (clang, ASan + UBSan) -------------------------------------------
  file(GLOB JOINTFIT_FUZZERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/fuzz/*_fuzz.cpp)
  target_compile_options(jointfit_core PRIVATE -fsanitize=fuzzer-no-link,address,undefined -g -O1)
  foreach(src ${JOINTFIT_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE jointfit_core)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -g -O1)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
else()
  # ---- native tests, benchmarks, tools ----------------------------------------------------
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(Threads REQUIRED)
  file(GLOB JOINTFIT_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/native/*_test.cpp)
  add_executable(jointfit_tests ${JOINTFIT_TESTS})
  target_include_directories(jointfit_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/native)
  target_link_libraries(jointfit_tests PRIVATE jointfit_core GTest::gtest_main Threads::Threads)
  target_compile_definitions(jointfit_tests PRIVATE
    JOINTFIT_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
    JOINTFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  include(GoogleTest)
  gtest_discover_tests(jointfit_tests DISCOVERY_TIMEOUT 60)

  add_executable(jointfit_reproduce ${CMAKE_SOURCE_DIR}/wasm/tools/reproduce.cpp)
  target_link_libraries(jointfit_reproduce PRIVATE jointfit_core Threads::Threads)
  add_executable(jointfit_bench ${CMAKE_SOURCE_DIR}/wasm/tools/bench.cpp)
  target_link_libraries(jointfit_bench PRIVATE jointfit_core Threads::Threads)
  file(GLOB JOINTFIT_NATIVE_TOOLS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/wasm/tools/native_*.cpp)
  foreach(src ${JOINTFIT_NATIVE_TOOLS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(jointfit_${name} ${src})
    target_link_libraries(jointfit_${name} PRIVATE jointfit_core Threads::Threads)
  endforeach()
endif()
