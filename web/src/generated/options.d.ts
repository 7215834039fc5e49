// Written by wasm/tools/native_registry_json.cpp (scripts/build.sh): the option values the core
// takes as strings, as TypeScript unions. web/src/wasm/jointfit.d.mts imports them.
export type FitStart = 'best' | 'algebraic' | 'sara';
export type SchwartzOrigin = 'joint' | 'midpoint' | 'reference-centroid' | 'moving-centroid';
export type Layout = 'opposite' | 'angled';
export type AngleLaw = 'symmetric' | 'one-sided';
export type Scenario = 'A' | 'B';
export type Noise = 'independent' | 'collective' | 'combined';
export type BootstrapMode = 'block' | 'frames';
export type Side = 'left' | 'right';
export type Joint = 'knee' | 'hip' | 'ankle' | 'shoulder' | 'elbow' | 'wrist';
export type ArtefactPrior = 'typical' | 'none' | 'high';
export type Prior = 'anatomical' | 'none';
