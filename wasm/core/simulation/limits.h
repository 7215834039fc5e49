// The ranges the virtual joint's calls accept from a caller: simulate (SimulationOptions), the
// grid's reproduceCell (ReproductionOptions) and scoreInDesign. This is the one place they are
// defined: wasm/bindings/bindings.cpp checks them, and wasm/tools/native_registry_json.cpp writes
// them into web/src/generated/schema.json, from which the CLI, the worker and teaching mode read
// them.
#pragma once

namespace jointfit {

/// Frames of a simulated trial (simulate, and the grid's trials): at least the 4 frames a pose
/// sequence needs for a relative motion to estimate from, at most 10^6 (about 190 MB of markers).
constexpr int kSimulatedFramesMin = 4;
constexpr int kSimulatedFramesMax = 1000000;
/// The range of motion (deg): the moving segment's angle stays within +-180 deg.
constexpr double kSimulatedRomDegMin = 0.0;
constexpr double kSimulatedRomDegMax = 180.0;
/// The marker noise's SD per coordinate (mm).
constexpr double kSimulatedNoiseSdMmMin = 0.0;
constexpr double kSimulatedNoiseSdMmMax = 100.0;
/// Scenario B's random global motion: a size, never negative (mm, deg).
constexpr double kGlobalMotionMin = 0.0;
/// Eq. 3's planes at +-planeOffsetMm from the joint centre: exclusive of 0, up to 1 m.
constexpr double kPlaneOffsetMmMax = 1000.0;
/// Trials per grid cell (jointfit_reproduce --trials, the CLI's reproduce --trials).
constexpr int kReproductionTrialsMin = 1;
constexpr int kReproductionTrialsMax = 1000000;
/// Trial indices of one grid cell (reproduceCell's [begin, end)).
constexpr int kGridTrialsMax = 10000000;

}  // namespace jointfit
