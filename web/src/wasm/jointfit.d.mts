// Types of the jointfit WebAssembly module (wasm/bindings/bindings.cpp), kept by hand.
// Every call returns Ok<T> or Err; none throws for bad input. The option values the core takes as
// strings are the unions of ../generated/options.d.ts, written by the core (schema.json has their
// defaults and every numeric option's range and unit).
import type { AngleLaw, ArtefactPrior, BootstrapMode, FitStart, Joint, Layout, Noise, Prior, Scenario, SchwartzOrigin, Side } from '../generated/options.d.ts';
export type { AngleLaw, ArtefactPrior, BootstrapMode, FitStart, Joint, Layout, Noise, Prior, Scenario, SchwartzOrigin, Side };

export interface JointfitError { code: string; message: string }
export type Ok<T> = { ok: true; value: T };
export type Err = { ok: false; error: JointfitError };
export type Outcome<T> = Ok<T> | Err;

export interface TrialData {
  frames: number; markers: number; labels: string[]; rateHz: number; firstFrame: number;
  /** frames x markers x 3, mm, NaN = missing */
  xyz: Float64Array;
  /** set by openTrial (web/src/lib/jointfit.js): the trial is kept in the module under this handle */
  handle?: number;
}
/** A trial kept in the module (openTrial): its handle and shape, without the marker data. */
export interface KeptTrial { handle: number; frames: number; markers: number; labels: string[]; firstFrame: number; rateHz?: number }
export interface Event { label: string; context: string; timeS: number; frame: number }
export interface RecordingData {
  format: 'c3d' | 'vicon-csv' | 'qualisys-tsv' | 'motion-analysis-csv' | 'optitrack-csv' | 'trc' | 'csv';
  trial: TrialData; sourceUnits: string; subjects: string[]; notes: string[]; events: Event[];
  modelOutputs: string[]; modelOutputKinds: string[]; analogChannels: number; analogRateHz: number;
  /** missing samples per marker */
  gaps: Int32Array;
}
export interface EstimateOptions {
  minPairAngleDeg?: number; maxPairs?: number; pairSeed?: number; maxIterations?: number;
  stackedSvd?: boolean; warnRomDeg?: number; bootstrap?: number; bootstrapSeed?: number;
  bootstrapMode?: BootstrapMode; bootstrapBlockLength?: number; accuracy?: number; accuracySeed?: number; keepNonRigid?: boolean;
  /** the angle-locked skin artefact the expected error adds as a literature prior (default: schema.json's) */
  artefactPrior?: ArtefactPrior;
  fitStart?: FitStart; schwartzOrigin?: SchwartzOrigin;
}
export interface AnalyseRequest {
  reference: number[]; moving: number[]; methods: string[];
  /** trial frame indices (0-based), -1 = whole trial */
  first?: number; last?: number; atFrame?: number;
  options?: EstimateOptions;
  /** include per-frame transforms, residuals, issues and relative angles */
  perFrame?: boolean;
  /** re-run without the markers that are not rigid with their segment (where >= 3 remain) */
  dropNonRigid?: boolean;
  /** analysis/anatomy.h: side and joint (else from the labels / fileName), 1-2 landmark marker indices */
  side?: Side; joint?: JointNameData; landmarks?: number[]; fileName?: string;
  /** the anatomical prior of the fused method (analysis/fusion.h), and a static trial whose landmarks give it */
  prior?: Prior; priorTrial?: { bytes: Uint8Array; fileName?: string };
}
export interface Line { point: Float64Array; direction: Float64Array }
export interface SegmentPosesData {
  markers: Int32Array; shape: Float64Array; framesWithPose: number; framesTooFewMarkers: number;
  framesCollinear: number; framesNonRigid: number; framesExcluded: number; rigidityThresholdMm: number;
  /** noise SD from the fit residuals; RMS distance from the markers' line; per-frame SD of the rotation about it */
  noiseMm: number; offLineMm: number; lineRotationSdDeg: number;
  nonRigidFrames: Int32Array;
  /** perFrame only: 12 per frame (R row-major, then t), NaN where the frame has no pose */
  transforms?: Float64Array; rmsResidualMm?: Float64Array;
  /** perFrame only: 0 none, 1 too few markers, 2 collinear, 3 non-rigid, 4 excluded */
  issue?: Int32Array;
}
export interface MethodResult {
  method: string; kind: 'axis' | 'centre'; status: string; message: string;
  framesUsed: number; romDeg: number; secondaryRomDeg: number; warnings: string[];
  /** findings that the result is implausible (analysis/plausibility.h); each is also a warning */
  plausibility: string[];
  /** The hinge-or-ball reading (core joint_reading.h), the same on every result of one estimate. */
  /** the verdict (core: analysis.h resultQuality): from the expected error and blocking findings */
  quality?: { verdict: 'good' | 'fair' | 'poor'; reasons: string[]; advice: string };
  jointReading?: { kind: 'hinge' | 'ball' | 'unclear'; ratio: number; expectedHingeRatio: number; hingeUpperRatio: number; noiseDeg: number; words: string };
  side: Side | null; sideSource: 'user' | 'labels' | 'file-name' | null;
  joint: JointNameData | null; jointSource: 'user' | 'labels' | 'file-name' | null;
  /** axes: 'subject-right' or 'largest-component' (the old rule; directionNote says why); null for centres */
  directionConvention: 'subject-right' | 'largest-component' | null;
  subjectRightFrom: 'epicondyles' | 'bilateral-markers' | 'midline' | null; directionNote: string | null;
  /** axes: marker indices whose midpoint placed the axis point (empty: nearest the segments' midpoint) */
  centreLandmarks: Int32Array;
  axis?: { lab: Line & { frame: number }; reference: Line; moving: Line };
  centre?: { lab: Float64Array; frame: number; reference: Float64Array; moving: Float64Array };
  singularValues?: Float64Array; residualRmsMm?: number; axisMismatchDeg?: number;
  pairsUsed?: number; iterations?: number;
  bootstrap?: { resamples: number; failed: number; coneHalfAngleDeg: number; pointSpreadMm: number; mode: BootstrapMode; blockLength: number };
  /** simulated accuracy (options.accuracy > 0): eq3Mm and angleDeg for axes, centreMm for centres */
  accuracy?: { trials: number; failed: number; eq3Mm?: Quantiles; angleDeg?: Quantiles; centreMm?: Quantiles;
    /** the parts of the quantiles above (combined in quadrature): the trial's measured noise, and the literature prior */
    artefactPrior: ArtefactPrior;
    observedEq3Mm?: Quantiles; observedAngleDeg?: Quantiles; observedCentreMm?: Quantiles;
    priorEq3Mm?: Quantiles; priorAngleDeg?: Quantiles; priorCentreMm?: Quantiles;
    /** the prior's angle-locked cluster translation (mm) and rotation (deg), SD, reference and moving */
    priorMm: Float64Array; priorDeg: Float64Array;
    /** a kept non-rigid marker's measured motion, simulated as sliding (0: none) */
    slidingMm: number; collectiveSplit: 'equal' | 'reference' | 'moving'; biasCorrectionMm: number;
    noise: { independentSdMm: Float64Array; independentPhi: Float64Array; collectiveSdMm: number; collectivePhi: number; rotationSdDeg?: number; rotationPhi?: number } };
  /** Geometric and cylinder fits: every start tried. */
  fitStarts?: { from: Exclude<FitStart, 'best'>; cost: number; iterations: number; converged: boolean; kept: boolean }[];
}
export interface AnalysisData {
  poses: { reference: SegmentPosesData; moving: SegmentPosesData };
  framesUsed: number; frames?: Int32Array;
  motion: { romDeg: number; secondaryRomDeg: number; angleDeg?: Float64Array };
  atFrame: number; jointReference: Float64Array; jointMoving: Float64Array;
  results: MethodResult[];
  /** markers not rigid with their segment (core: pose/marker_rigidity.h) */
  nonRigidMarkers: MarkerMotion[];
  /** dropNonRigid: the markers left out (figures from the run that named them) */
  droppedMarkers: MarkerMotion[];
  /** warnings about the segments; every result's warnings start with these */
  segmentWarnings: string[];
}
export interface MarkerMotion {
  marker: number; label: string; segment: 'reference' | 'moving';
  /** RMS displacement relative to the rigid fit of `relativeTo`; what a rigid marker would show; the noise-corrected motion */
  rmsMm: number; expectedRmsMm: number; motionMm: number;
  /** fraction of the displacement explained by a cubic in the joint angle (NaN: no angle) */
  angleR2: number; frames: number; distancesOnly: boolean; relativeTo: string[];
}
export interface SimulationOptions {
  scenario?: Scenario; noise?: Noise; romDeg?: number; frames?: number;
  noiseSdMm?: number; angleLaw?: AngleLaw; layout?: Layout;
  globalTranslationMm?: number; globalRotationDeg?: number; ball?: boolean; seed?: number;
}
export interface SimulationData {
  trial: TrialData; reference: Int32Array; moving: Int32Array; referenceDesign: Float64Array;
  axisDesign: Line; angleDeg: Float64Array;
  /** unit vector (design frame) toward the moving cluster at the angle law's mean angle (simulation/axis_shift.h) */
  towardMoving: Float64Array;
}
export interface ReproductionOptions extends EstimateOptions {
  trials?: number; seed?: number; frames?: number; noiseSdMm?: number; angleLaw?: AngleLaw;
  layout?: Layout; globalTranslationMm?: number; globalRotationDeg?: number;
  /** Eq. 3 planes at ±this from the joint centre (mm; default 10) */
  planeOffsetMm?: number;
}
export interface GridCell { scenario: Scenario; noise: Noise; romDeg: number }
export interface CellRow { scenario: string; noise: string; romDeg: number; method: string; rmsCm: number;
  /** Eq. 4 over all trials, failures as infinite distances (Infinity if any failed) */ rmsAllCm: number;
  /** median over all trials, failures as infinite distances */ medianCm: number; trials: number; failures: number }
export type JointNameData = Joint;
export interface Cluster { markers: Int32Array; rigidityMm: number; visibleFraction: number; subject: string;
  /** the body part its labels name (analysis/anatomy.h), its side, and whether it is a label group */
  part: 'pelvis' | 'thigh' | 'shank' | 'foot' | 'trunk' | 'head' | 'upper-arm' | 'forearm' | 'hand' | 'other';
  side: Side | null; labelled: boolean }
export interface SegmentSuggestionData {
  message: string; clusters: Cluster[]; reference: number; moving: number; relativeRomDeg: number;
  side: Side | null; sideSource: 'user' | 'labels' | 'file-name' | null;
  joint: JointNameData | null; jointSource: 'user' | 'labels' | 'file-name' | null;
  /** 'fused' for a hip or knee whose landmarks are found, else functionalMethod */
  defaultMethod: 'fused' | 'score' | 'sara' | null;
  /** 'score' for a hip or a ball-like motion, 'sara' for a knee, a hinge or an unclear motion */
  functionalMethod: 'score' | 'sara' | null;
  /** proposed lateral, medial landmark of a knee (marker indices), or empty */
  landmarks: Int32Array; stillMarkers: Int32Array; anatomical: boolean; jointLike: boolean; thresholdMm: number;
  /** the pair's joint residual, and what the two clusters' own deformation explains of it (mm) */
  jointResidualMm: number; explainedResidualMm: number;
  /** said of the pair (a residual far beyond what the clusters explain) */
  warnings: string[];
}
/** suggestSegments found no pair: code 'no-suggestion', with the clusters it found. */
export type NoSuggestion = { ok: false; error: JointfitError & { code: 'no-suggestion'; clusters: Cluster[] } };
/** One line of the core's list of error codes (util/error_codes.h); web/src/generated/error-codes.json holds the same. */
export interface ErrorCodeInfo { code: string; source: 'status' | 'reader' | 'binding' | 'js'; meaning: string }

/** One line of the core's method registry (estimators/method_registry.h); web/src/generated/methods.json holds the same. */
export interface MethodInfo {
  id: string; kind: 'axis' | 'centre'; family: 'transformation' | 'fit'; needsMarkers: boolean;
  name: string; short: string; colour: string;
}
export interface SegmentOptions { fileName?: string; side?: Side; joint?: JointNameData }

export interface JointfitModule {
  methods(): MethodInfo[];
  errorCodes(): ErrorCodeInfo[];
  readFile(bytes: Uint8Array, fileName: string): Outcome<RecordingData>;
  analyse(xyz: Float64Array, frames: number, markers: number, labels: string[], request: AnalyseRequest): Outcome<AnalysisData>;
  simulate(options: SimulationOptions): Outcome<SimulationData>;
  /** local -> design fit of the reference shape, axes mapped into the design frame, Eq. 3 (mm; Infinity = failure) */
  scoreInDesign(shapeLocal: Float64Array, referenceDesign: Float64Array, axes: { point: ArrayLike<number>; direction: ArrayLike<number> }[], planeOffsetMm: number):
    Outcome<{ R: Float64Array; t: Float64Array; axes: Line[]; distances: Float64Array }>;
  reproductionGrid(): Outcome<{ cells: GridCell[]; methods: string[] }>;
  /** Eq. 3 distances (mm), [trial][method]; Infinity = failure */
  reproduceCell(options: ReproductionOptions, cell: number, begin: number, end: number): Outcome<Float64Array>;
  summariseCell(cell: number, distances: Float64Array, trials: number): Outcome<CellRow[]>;
  writeText(xyz: Float64Array, frames: number, markers: number, labels: string[], rateHz: number, firstFrame: number,
            format: 'csv' | 'trc'): Outcome<string>;
  suggestSegments(xyz: Float64Array, frames: number, markers: number, labels: string[], options: SegmentOptions): Outcome<SegmentSuggestionData> | NoSuggestion;
  /** the file with virtual markers added (analysis/virtual_markers.h); format 'c3d' | 'trc' | 'csv' */
  writeVirtualMarkers(bytes: Uint8Array, fileName: string, joints: object[], format: string):
    Outcome<{ bytes: Uint8Array; labels: string[]; missingFrames: Int32Array; frames: number }>;
  /** two hip centres of a file compared in its pelvis frame (analysis/prior.h checkHipCentres) */
  checkHipCentres(bytes: Uint8Array, fileName: string, rightLabel: string, leftLabel: string): Outcome<HipCentreCheckData>;
  /** teaching mode's study of the fusion at one RoM (analysis/fusion_study.h) */
  fusionStudy(options: FusionStudyOptions): Outcome<FusionStudyData>;
  /** the RoMs teaching mode sweeps for "knee" or "hip" */
  fusionStudyRoms(joint: string): Outcome<Float64Array>;
  /** side and joint a file name names (analysis/anatomy.h sideFromFileName, jointFromFileName) */
  identityFromFileName(fileName: string): Outcome<{ side: Side | null; joint: JointNameData | null }>;
  /** the method when none is asked for (analysis/segments.h functionalMethodFor) */
  defaultMethod(query: { joint: JointNameData | null; jointKind: 'hinge' | 'ball' | 'unclear' | null }): Outcome<{ method: 'score' | 'sara'; reason: string }>;
  /** the labels of a result's virtual markers (analysis/virtual_markers.h defaultVirtualLabels, or labels checked) */
  virtualLabels(query: { kind: 'axis' | 'centre'; side?: Side | null; joint?: JointNameData | null; labels?: string[]; movingCopy?: boolean }): Outcome<string[]>;
  /** summariseCell's rows as the reproduce CSV (simulation/reproduction.h reproductionCsv) */
  reproductionCsv(rows: CellRow[]): Outcome<string>;
  /** bytes of the wasm heap in use by malloc */
  memoryInUse(): number;
  /** readFile, keeping the decoded trial in the module under `handle` (until releaseTrial) */
  openTrial(bytes: Uint8Array, fileName: string): Outcome<RecordingData & { handle: number }>;
  releaseTrial(handle: number): Outcome<boolean>;
  /** analyse on a kept trial; onProgress(done, total, stage) before each method (and expected error) */
  analyseKept(handle: number, request: AnalyseRequest, onProgress?: (done: number, total: number, stage: string) => void): Outcome<AnalysisData>;
  suggestSegmentsKept(handle: number, options: SegmentOptions): Outcome<SegmentSuggestionData> | NoSuggestion;
  writeTextKept(handle: number, format: 'csv' | 'trc'): Outcome<string>;
  HEAP8: Int8Array;
}

export default function createJointfit(options?: object): Promise<JointfitModule>;

export interface Quantiles { median: number; p95: number }

export interface FusionStudyOptions {
  joint?: 'knee' | 'hip'; romDeg?: number; trials?: number; frames?: number; artefactMm?: number; accuracyTrials?: number; seed?: number;
}
export interface FusionStudyQuartiles { p25: number; median: number; p75: number }
export interface FusionStudyScore {
  functionalMm: number; anatomicalMm: number; fusedMm: number; fusedP95Mm: number; anatomicalWeight: number; agree: boolean; message: string;
}
export interface FusionStudyData {
  joint: string; romDeg: number; trials: number; failures: number;
  functionalMm: FusionStudyQuartiles; anatomicalMm: FusionStudyQuartiles; fusedMm: FusionStudyQuartiles;
  coverage: number; anatomicalWeight: number; disagreements: number; scores: FusionStudyScore[];
}

export interface HipCentreCheckData {
  frames: number;
  right: Float64Array; left: Float64Array; predictedRight: Float64Array; predictedLeft: Float64Array;
  mirrorMm: number; rightFromPredictionMm: number; leftFromPredictionMm: number;
}
